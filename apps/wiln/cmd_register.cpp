// `wiln register`: registers a reading point cloud to a reference with the report's ICP chain (§3.2).
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "wiln/core/config.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/core/transform.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/registration/standalone.hpp"

namespace wiln::cli {
namespace {

struct RegisterArgs {
  std::string reading, reference, initial, initial_matrix, config, truth;
  bool json = false;
  bool trace = false;
};

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

void print_trace(const registration::StandaloneResult& out, const std::optional<Isometry3>& truth) {
  std::cout << "stage iter  step_cm  step_deg   kept   trim_m  kept_median_range_m  mean_err_m  smallest_eig"
            << (truth ? "  err_cm" : "") << "\n";
  for (size_t s = 0; s < out.stages.size(); ++s) {
    int i = 0;
    for (const auto& t : out.stages[s].trace) {
      std::cout << std::setw(5) << s + 1 << std::setw(5) << ++i << std::fixed << std::setprecision(3) << std::setw(9)
                << t.step_translation * 100 << std::setw(10) << t.step_rotation * 180 / M_PI << std::setw(7)
                << t.pairs_kept << std::setw(9) << t.trim_distance << std::setw(21) << t.kept_median_range
                << std::setw(12) << t.mean_error << std::setw(14) << std::setprecision(1)
                << (t.eigenvalues.size() ? t.eigenvalues(0) : 0.0);
      if (truth) std::cout << std::setprecision(2) << std::setw(8) << pose_error(t.estimate, *truth).translation * 100;
      std::cout << "\n" << std::defaultfloat;
    }
  }
}

int run_register(const RegisterArgs& a) {
  using namespace wiln::registration;
  const config::Document doc = config::Document::load(a.config);
  StandaloneConfig cfg = read_standalone_config(doc.section("registration"), doc.section("register"));

  io::ReadStats rs, qs;
  const PointCloud reading = io::read_cloud(a.reading, {}, &rs);
  const PointCloud reference = io::read_cloud(a.reference, {}, &qs);
  if (reading.empty()) throw Error(a.reading + ": no valid points");
  if (reference.empty()) throw Error(a.reference + ": no valid points");

  Isometry3 initial = Isometry3::Identity();
  if (!a.initial.empty() && !a.initial_matrix.empty()) throw Error("give --initial or --initial-matrix, not both");
  if (!a.initial.empty()) initial = parse_xyz_rpy(a.initial);
  if (!a.initial_matrix.empty()) initial = read_matrix_file(a.initial_matrix);
  std::optional<Isometry3> truth;
  if (!a.truth.empty()) truth = read_matrix_file(a.truth);

  StandaloneRegistration reg(cfg);
  reg.set_tracing(a.trace);
  const auto tp = std::chrono::steady_clock::now();
  reg.set_reference(reference);
  const double prep_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tp).count();
  const StandaloneResult out = reg.register_reading(reading, initial);
  const IcpResult& r = out.final_stage;

  std::optional<PoseError> err;
  if (truth) err = pose_error(r.transform, *truth);

  if (a.json) {
    std::ostringstream o;
    o << std::setprecision(10) << "{\"transform\": [";
    const Eigen::Matrix4d M = r.transform.matrix();
    for (int i = 0; i < 16; ++i) o << (i ? ", " : "") << M(i / 4, i % 4);
    o << "], \"converged\": " << (r.converged ? "true" : "false") << ", \"usable\": " << (r.usable() ? "true" : "false")
      << ", \"stop_reason\": \"" << to_string(r.stop_reason) << "\", \"message\": \"" << r.message << "\""
      << ", \"iterations\": " << out.total_iterations << ", \"stages\": " << out.stages.size()
      << ", \"residual\": " << json_number(r.residual) << ", \"overlap\": " << json_number(r.overlap)
      << ", \"pairs\": " << r.pairs << ", \"eigenvalues\": [";
    for (Eigen::Index i = 0; i < r.eigenvalues.size(); ++i) o << (i ? ", " : "") << json_number(r.eigenvalues(i));
    o << "], \"reading_points\": " << reading.size() << ", \"reference_points\": " << reference.size()
      << ", \"dropped_invalid\": [" << rs.dropped() << ", " << qs.dropped() << "]"
      << ", \"time_ms\": " << json_number(out.time_ms) << ", \"prep_ms\": " << json_number(prep_ms);
    if (err) o << ", \"error_translation_m\": " << json_number(err->translation) << ", \"error_rotation_deg\": "
               << json_number(err->rotation * 180.0 / M_PI);
    o << "}\n";
    std::cout << o.str();
  } else {
    std::cout << "reading   " << a.reading << ": " << reading.size() << " points (" << rs.dropped()
              << " invalid dropped)\n"
              << "reference " << a.reference << ": " << reference.size() << " points (" << qs.dropped()
              << " invalid dropped)\n";
    for (size_t s = 0; s < out.stages.size(); ++s) {
      const auto& st = out.stages[s];
      std::cout << "stage " << s + 1 << " (" << out.stage_names[s] << "): " << to_string(st.stop_reason) << " after "
                << st.iterations << " iterations, residual " << std::setprecision(4) << st.residual << " m, overlap "
                << st.overlap << "\n";
    }
    if (a.trace) print_trace(out, truth);
    std::cout << "transform (reading -> reference):\n" << format_matrix(r.transform, 7);
    std::cout << std::setprecision(4) << "stop: " << to_string(r.stop_reason) << ", iterations " << out.total_iterations
              << ", residual " << r.residual << " m, overlap " << r.overlap << ", pairs " << r.pairs << "\n";
    std::int64_t searches = 0, reused = 0;
    for (const auto& st : out.stages) {
      searches += st.kd_searches;
      reused += st.kd_reused;
    }
    std::cout << "time: registration " << out.time_ms << " ms, reference preparation " << prep_ms
              << " ms; kd-tree searches " << searches << ", answered from the neighbour cache " << reused << "\n";
    if (err)
      std::cout << "error against " << a.truth << ": " << std::setprecision(3) << err->translation * 100.0
                << " cm, " << err->rotation * 180.0 / M_PI << " deg\n";
  }
  if (!r.usable()) {
    std::cerr << "wiln: registration failed: " << to_string(r.stop_reason) << ": " << r.message << "\n";
    return 1;
  }
  return 0;
}

const Registrar reg{Command{"register", [](CLI::App& app, int& exit_code) {
  auto args = std::make_shared<RegisterArgs>();
  auto* c = app.add_subcommand("register", "Register a reading point cloud to a reference (ICP, report §3.2)");
  c->add_option("--reading", args->reading, "Reading point cloud (PLY, PCD, VTK, CSV, KITTI .bin)")->required();
  c->add_option("--reference", args->reference, "Reference point cloud")->required();
  c->add_option("--initial", args->initial, "Initial guess \"x y z roll pitch yaw\" (m, rad)");
  c->add_option("--initial-matrix", args->initial_matrix, "Initial guess as a 4x4 matrix file");
  c->add_option("--config", args->config, "YAML configuration (default: built-in Table 1 values)");
  c->add_option("--truth", args->truth, "Reference transform (4x4 file) to report the error against");
  c->add_flag("--json", args->json, "Print the result as one JSON object");
  c->add_flag("--trace", args->trace, "Print every ICP iteration (step, kept pairs, trim distance, ...)");
  c->callback([args, &exit_code] { exit_code = run_register(*args); });
}}};

}  // namespace
}  // namespace wiln::cli
