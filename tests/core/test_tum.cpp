#include <gtest/gtest.h>

#include "wiln/core/error.hpp"
#include "wiln/core/io/tum.hpp"

using wiln::io::parse_tum;

TEST(Tum, ReadsPosesSkippingCommentsAndNormalizing) {
  const auto p = parse_tum("# t x y z qx qy qz qw\n\n1.0 1 2 3 0 0 0 1\n2.5 4 5 6 0 0 0.7071068 0.7071068\n", "t.tum");
  ASSERT_EQ(p.size(), 2u);
  EXPECT_DOUBLE_EQ(p[1].t, 2.5);
  EXPECT_NEAR(p[1].pose.translation().z(), 6.0, 1e-12);
  EXPECT_NEAR(wiln::yaw_of(p[1].pose.rotation()), M_PI / 2, 1e-6);
  EXPECT_NEAR(p[1].pose.rotation().determinant(), 1.0, 1e-12);
}

TEST(Tum, RejectsBadLinesNamingThem) {
  auto message = [](const std::string& text) {
    try {
      parse_tum(text, "bad.tum");
    } catch (const wiln::FileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("1 2 3\n").find("bad.tum: line 1"), std::string::npos);
  EXPECT_NE(message("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1 9\n").find("bad.tum: line 2"), std::string::npos);
  EXPECT_NE(message("1 0 0 nan 0 0 0 1\n").find("non-finite"), std::string::npos);
  EXPECT_NE(message("1 0 0 0 0 0 0 2\n").find("quaternion"), std::string::npos);
  EXPECT_NE(message("2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n").find("not after"), std::string::npos);
  EXPECT_NE(message("1 0 0 x 0 0 0 1\n").find("not a number"), std::string::npos);
  EXPECT_NE(message("# only a comment\n").find("no poses"), std::string::npos);
}
