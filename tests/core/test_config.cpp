#include <gtest/gtest.h>

#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"

using namespace wiln;

TEST(Config, UnknownKeyIsAnErrorNamingItsPath) {
  auto root = config::load_string("matcher:\n  knn: 7\n  knnn: 3\n");
  config::Section s(root, "registration");
  auto m = s.child("matcher");
  EXPECT_EQ(m.integer("knn", 1, 1, 100), 7);
  try {
    m.finish();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("registration.matcher.knnn"), std::string::npos) << msg;
    EXPECT_NE(msg.find("did you mean 'knn'"), std::string::npos) << msg;
  }
}

TEST(Config, RangeAndTypeErrors) {
  auto root = config::load_string("a: 2.5\nb: text\nc: [1, 2]\nd: maybe\n");
  config::Section s(root, "");
  EXPECT_THROW(s.number("a", 0, 0, 1), ConfigError);
  EXPECT_THROW(s.number("b", 0, 0, 1), ConfigError);
  EXPECT_THROW(s.numbers("c", {}, 3), ConfigError);
  EXPECT_THROW(s.flag("d", false), ConfigError);
  EXPECT_THROW(s.text("b", "", {"x", "y"}), ConfigError);
  EXPECT_DOUBLE_EQ(s.number("missing", 4.0, 0, 10), 4.0);
  EXPECT_THROW(config::load_string("a: [1, 2"), ConfigError);
}
