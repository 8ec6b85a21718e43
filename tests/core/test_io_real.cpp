// Every reader on every real file in ../shared/data (counts asserted exactly as found in the files).
#include <gtest/gtest.h>

#include <cmath>

#include "test_io_helpers.hpp"
#include "test_support.hpp"
#include "wiln/core/io/io.hpp"

using namespace wiln;

namespace {

void expect_ranges_within(const PointCloud& c, float max_range) {
  ASSERT_GT(c.size(), 0);
  const Eigen::VectorXf r = c.points().colwise().norm();
  EXPECT_LE(r.maxCoeff(), max_range);
  EXPECT_TRUE(c.points().allFinite());
  EXPECT_EQ(c.count_invalid().total(), 0);
}

struct PlyCase {
  const char* file;
  std::int64_t in_file, zero;
};

}  // namespace

TEST(IoRealPly, SmallGicpCountsAndZeroPoints) {
  for (const PlyCase pc : {PlyCase{"small_gicp/source.ply", 69792, 5107}, PlyCase{"small_gicp/target.ply", 69088, 5032}}) {
    SCOPED_TRACE(pc.file);
    WILN_REQUIRE_DATA(pc.file);
    io::ReadStats st;
    const PointCloud c = io::read_cloud(data_path_, {}, &st);
    EXPECT_EQ(st.points_in_file, pc.in_file);
    EXPECT_EQ(st.dropped_zero, pc.zero);
    EXPECT_EQ(st.dropped_non_finite, 0);
    EXPECT_EQ(c.size(), pc.in_file - pc.zero);
    ASSERT_TRUE(c.has(descriptor::kIntensity));  // scalar_intensity
    EXPECT_EQ(c.descriptors().size(), 1u);
    EXPECT_GE(c.descriptor(descriptor::kIntensity).minCoeff(), 0.0f);
    expect_ranges_within(c, 78.5f);

    io::ReadOptions keep;
    keep.keep_invalid = true;
    io::ReadStats st2;
    const PointCloud all = io::read_cloud(data_path_, keep, &st2);
    EXPECT_EQ(all.size(), pc.in_file);
    EXPECT_EQ(st2.dropped(), 0);
    EXPECT_EQ(all.count_invalid().zero, pc.zero);
  }
}

TEST(IoRealVtk, LibpointmatcherClouds) {
  struct Case {
    const char* file;
    Eigen::Index n;
  };
  for (const Case k : {Case{"libpointmatcher/cloud.00000.vtk", 24989}, Case{"libpointmatcher/cloud.00001.vtk", 25193},
                       Case{"libpointmatcher/cloud.00002.vtk", 24154}}) {
    SCOPED_TRACE(k.file);
    WILN_REQUIRE_DATA(k.file);
    io::ReadStats st;
    const PointCloud c = io::read_cloud(data_path_, {}, &st);
    EXPECT_EQ(st.points_in_file, k.n);
    EXPECT_EQ(c.size(), k.n);
    EXPECT_TRUE(c.descriptors().empty());
    expect_ranges_within(c, 74.5f);
  }
  WILN_REQUIRE_DATA("libpointmatcher/cloud.00000.vtk");
  const PointCloud c = io::read_cloud(data_path_);
  // First and last points as printed in the file.
  EXPECT_FLOAT_EQ(c.point(0).x(), -3.79521f);
  EXPECT_FLOAT_EQ(c.point(0).y(), 0.0131325f);
  EXPECT_FLOAT_EQ(c.point(0).z(), -0.95763f);
  EXPECT_FLOAT_EQ(c.point(c.size() - 1).x(), 0.438149f);
  EXPECT_FLOAT_EQ(c.point(c.size() - 1).z(), 6.72051f);
}

TEST(IoRealVtk, NorlabScansIntensityAndTime) {
  struct Case {
    const char* file;
    Eigen::Index n;
  };
  for (const Case k : {Case{"norlab_icp_mapper/scans/cloud_1690309709_285305600.vtk", 41400},
                       Case{"norlab_icp_mapper/scans/cloud_1690309709_385259008.vtk", 41339},
                       Case{"norlab_icp_mapper/scans/cloud_1690309709_485205504.vtk", 41195},
                       Case{"norlab_icp_mapper/scans/cloud_1690309709_585157888.vtk", 41282}}) {
    SCOPED_TRACE(k.file);
    WILN_REQUIRE_DATA(k.file);
    io::ReadStats st;
    const PointCloud c = io::read_cloud(data_path_, {}, &st);
    EXPECT_EQ(st.points_in_file, k.n);
    EXPECT_EQ(c.size(), k.n);
    ASSERT_TRUE(c.has(descriptor::kIntensity));
    ASSERT_TRUE(c.has(descriptor::kTime));
    EXPECT_EQ(c.descriptors().size(), 2u);
    const auto& t = c.descriptor(descriptor::kTime);
    // "t" is nanoseconds within a 10 Hz sweep: seconds in [0, 0.1).
    EXPECT_EQ(t.minCoeff(), 0.0f);
    EXPECT_GT(t.maxCoeff(), 0.099f);
    EXPECT_LT(t.maxCoeff(), 0.1f);
    EXPECT_EQ(c.stamp, 0.0);  // relative times: no absolute stamp in the file
    const auto& in = c.descriptor(descriptor::kIntensity);
    EXPECT_GE(in.minCoeff(), 0.0f);
    EXPECT_LE(in.maxCoeff(), 255.0f);
    expect_ranges_within(c, 196.0f);
  }
  WILN_REQUIRE_DATA("norlab_icp_mapper/scans/cloud_1690309709_285305600.vtk");
  const PointCloud c = io::read_cloud(data_path_);
  EXPECT_FLOAT_EQ(c.point(0).x(), 4.39017f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kIntensity)(0, 0), 36.0f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kTime)(0, 1), 3000e-9f);
  EXPECT_FLOAT_EQ(c.descriptor(descriptor::kTime)(0, 3), 21000e-9f);
}

TEST(IoRealCsv, CarCloudsWithAndWithoutHeader) {
  {
    WILN_REQUIRE_DATA("libpointmatcher/car_cloud400.csv");  // header x,y,z,nx,ny,nz and " , " separators
    io::ReadStats st;
    const PointCloud c = io::read_cloud(data_path_, {}, &st);
    EXPECT_EQ(st.points_in_file, 24989);
    EXPECT_EQ(c.size(), 24989);
    ASSERT_TRUE(c.has(descriptor::kNormals));
    EXPECT_TRUE(c.find(descriptor::kNormals)->is_direction);
    const Eigen::VectorXf len = c.descriptor(descriptor::kNormals).colwise().norm();
    EXPECT_NEAR(len.minCoeff(), 1.0f, 1e-3f);
    EXPECT_NEAR(len.maxCoeff(), 1.0f, 1e-3f);
    EXPECT_FLOAT_EQ(c.point(0).x(), -3.5376f);
    EXPECT_FLOAT_EQ(c.point(0).y(), 0.639553f);
    EXPECT_FLOAT_EQ(c.descriptor(descriptor::kNormals)(2, 0), 0.982953f);
  }
  {
    // No header, blank-separated. The data README says 25 192 points; the file holds 25 193 rows.
    WILN_REQUIRE_DATA("libpointmatcher/car_cloud401.csv");
    io::ReadStats st;
    const PointCloud c = io::read_cloud(data_path_, {}, &st);
    EXPECT_EQ(st.points_in_file, 25193);
    EXPECT_EQ(c.size(), 25193);
    EXPECT_TRUE(c.descriptors().empty());
    EXPECT_FLOAT_EQ(c.point(0).x(), 2.6247663f);
    EXPECT_FLOAT_EQ(c.point(0).z(), -1.0169336f);
  }
}

TEST(IoRealCsv, TwoDimensionalFilesGetZeroZ) {
  for (const char* f : {"libpointmatcher/2D_oneBox.csv", "libpointmatcher/2D_twoBoxes.csv"}) {
    SCOPED_TRACE(f);
    WILN_REQUIRE_DATA(f);
    const PointCloud c = io::read_cloud(data_path_);
    EXPECT_EQ(c.size(), 361);
    EXPECT_TRUE(c.points().row(2).isZero());
    EXPECT_GT(c.points().row(0).cwiseAbs().maxCoeff(), 0.1f);
  }
}

TEST(IoRealCsv, NonCloudCsvIsAClearError) {
  WILN_REQUIRE_DATA("libpointmatcher/carCloudList.csv");  // a list of poses, not points
  const std::string msg = test::expect_file_error([&] { io::read_cloud(data_path_); });
  EXPECT_NE(msg.find("carCloudList.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("x, y, z"), std::string::npos) << msg;
}
