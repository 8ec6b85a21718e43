// Side-by-side: wiln, PCL and Open3D point-to-plane ICP on the same points, the same initial guess
// (identity), the same matching distance (2 m), normals from the same k, one thread each; medians over
// three passes, all in one run so that the ratios are measured on the same machine at the same time.
#include <omp.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <open3d/Open3D.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <string>
#include <vector>

#include "wiln/core/io/io.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/icp.hpp"

using namespace wiln;
using Clock = std::chrono::steady_clock;

namespace {

double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

struct Outcome {
  double prep_ms = 0, icp_ms = 0;
  Isometry3 T = Isometry3::Identity();
};

constexpr int kNormalK = 10;
constexpr double kMaxDist = 2.0;
constexpr int kMaxIter = 40;

Outcome run_wiln(const PointCloud& src, const PointCloud& tgt, int knn, int normal_k, double trim) {
  registration::IcpConfig c;
  c.reading_filters.clear();
  c.matcher.knn = knn;
  c.matcher.max_distance = kMaxDist;
  c.reference.normals.knn = normal_k;
  c.trimmed_ratio = trim;
  c.error_minimizer.force_4dof = false;
  c.transformation_checkers.max_iterations = kMaxIter;
  registration::Icp icp(c);
  Outcome o;
  const auto t0 = Clock::now();
  icp.set_reference(tgt);
  const auto t1 = Clock::now();
  const auto r = icp.register_reading(src, Isometry3::Identity());
  const auto t2 = Clock::now();
  o.prep_ms = ms(t0, t1);
  o.icp_ms = ms(t1, t2);
  o.T = r.transform;
  return o;
}

pcl::PointCloud<pcl::PointNormal>::Ptr to_pcl(const PointCloud& c) {
  pcl::PointCloud<pcl::PointNormal>::Ptr p(new pcl::PointCloud<pcl::PointNormal>);
  p->resize(static_cast<size_t>(c.size()));
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    (*p)[static_cast<size_t>(i)].x = c.point(i).x();
    (*p)[static_cast<size_t>(i)].y = c.point(i).y();
    (*p)[static_cast<size_t>(i)].z = c.point(i).z();
  }
  return p;
}

void pcl_normals(pcl::PointCloud<pcl::PointNormal>::Ptr cloud) {
  pcl::NormalEstimation<pcl::PointNormal, pcl::PointNormal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(pcl::search::KdTree<pcl::PointNormal>::Ptr(new pcl::search::KdTree<pcl::PointNormal>));
  ne.setKSearch(kNormalK);
  ne.setViewPoint(0, 0, 0);
  ne.compute(*cloud);
}

Outcome run_pcl(const PointCloud& src, const PointCloud& tgt) {
  Outcome o;
  auto s = to_pcl(src), t = to_pcl(tgt);
  const auto t0 = Clock::now();
  pcl_normals(t);
  pcl_normals(s);  // IterativeClosestPointWithNormals takes normals on both sides
  const auto t1 = Clock::now();
  pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
  icp.setInputSource(s);
  icp.setInputTarget(t);
  icp.setMaxCorrespondenceDistance(kMaxDist);
  icp.setMaximumIterations(kMaxIter);
  icp.setTransformationEpsilon(1e-8);
  icp.setEuclideanFitnessEpsilon(1e-8);
  pcl::PointCloud<pcl::PointNormal> aligned;
  icp.align(aligned);
  const auto t2 = Clock::now();
  o.prep_ms = ms(t0, t1);
  o.icp_ms = ms(t1, t2);
  o.T.matrix() = icp.getFinalTransformation().cast<double>();
  return o;
}

std::shared_ptr<open3d::geometry::PointCloud> to_o3d(const PointCloud& c) {
  auto p = std::make_shared<open3d::geometry::PointCloud>();
  p->points_.resize(static_cast<size_t>(c.size()));
  for (Eigen::Index i = 0; i < c.size(); ++i) p->points_[static_cast<size_t>(i)] = c.point(i).cast<double>();
  return p;
}

Outcome run_open3d(const PointCloud& src, const PointCloud& tgt) {
  namespace reg = open3d::pipelines::registration;
  Outcome o;
  auto s = to_o3d(src), t = to_o3d(tgt);
  const auto t0 = Clock::now();
  t->EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(kNormalK));
  const auto t1 = Clock::now();
  const auto r = reg::RegistrationICP(*s, *t, kMaxDist, Eigen::Matrix4d::Identity(),
                                      reg::TransformationEstimationPointToPlane(),
                                      reg::ICPConvergenceCriteria(1e-6, 1e-6, kMaxIter));
  const auto t2 = Clock::now();
  o.prep_ms = ms(t0, t1);
  o.icp_ms = ms(t1, t2);
  o.T.matrix() = r.transformation_;
  return o;
}

struct Row {
  std::string name;
  std::function<Outcome()> fn;
};

}  // namespace

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 1;
  const std::filesystem::path dir = std::filesystem::path(WILN_SOURCE_DIR).parent_path() / "shared/data/small_gicp";
  const PointCloud src_full = io::read_cloud(dir / "source.ply"), tgt_full = io::read_cloud(dir / "target.ply");
  const Isometry3 truth = read_matrix_file((dir / "T_target_source.txt").string());
  PointCloud src_vox = src_full, tgt_vox = tgt_full;
  registration::VoxelGridFilter(0.25).apply(src_vox);
  registration::VoxelGridFilter(0.25).apply(tgt_vox);

  tbb::global_control tc(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(threads));
  omp_set_num_threads(threads);
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);

  std::printf("threads: %d; points full %ld/%ld, voxel 0.25 m %ld/%ld; normals k=%d; d_max %.1f m; ≤ %d iterations; medians of 3\n",
              threads, static_cast<long>(src_full.size()), static_cast<long>(tgt_full.size()),
              static_cast<long>(src_vox.size()), static_cast<long>(tgt_vox.size()), kNormalK, kMaxDist, kMaxIter);
  std::printf("%-44s %9s %9s %9s %8s %8s %10s\n", "run", "prep_ms", "icp_ms", "total_ms", "err_cm", "err_deg", "vs_wiln");
  for (int voxel = 0; voxel < 2; ++voxel) {
    const PointCloud& s = voxel ? src_vox : src_full;
    const PointCloud& t = voxel ? tgt_vox : tgt_full;
    const std::string suffix = voxel ? " [voxel 0.25]" : " [full]";
    std::vector<Row> rows = {
        {"wiln point-to-plane knn1 trim0.9" + suffix, [&] { return run_wiln(s, t, 1, kNormalK, 0.9); }},
        {"wiln point-to-plane knn7 n15 trim0.9" + suffix, [&] { return run_wiln(s, t, 7, 15, 0.9); }},
        {"open3d 0.16 point-to-plane" + suffix, [&] { return run_open3d(s, t); }},
        {"pcl 1.13 ICPWithNormals" + suffix, [&] { return run_pcl(s, t); }},
    };
    double wiln_total = 0;
    for (size_t k = 0; k < rows.size(); ++k) {
      std::vector<Outcome> passes;
      for (int p = 0; p < 3; ++p) passes.push_back(rows[k].fn());
      std::sort(passes.begin(), passes.end(),
                [](const Outcome& a, const Outcome& b) { return a.prep_ms + a.icp_ms < b.prep_ms + b.icp_ms; });
      const Outcome& m = passes[1];
      const double total = m.prep_ms + m.icp_ms;
      if (k == 0) wiln_total = total;
      const PoseError e = pose_error(m.T, truth);
      std::printf("%-44s %9.1f %9.1f %9.1f %8.2f %8.3f %9.2fx\n", rows[k].name.c_str(), m.prep_ms, m.icp_ms, total,
                  e.translation * 100, e.rotation * 180 / M_PI, total / wiln_total);
    }
  }
  return 0;
}
