#include "wiln/registration/standalone.hpp"

#include <chrono>

namespace wiln::registration {

StandaloneConfig read_standalone_config(config::Section registration, config::Section register_section) {
  StandaloneConfig c;
  c.chain = read_icp_config(std::move(registration));
  if (!register_section.present()) {
    c.coarse_stages.push_back(CoarseStage{});
  } else {
    for (auto& s : register_section.list("coarse_stages")) {
      CoarseStage st;
      st.name = s.text("name", "coarse");
      st.trimmed_ratio = s.number("trimmed_ratio", st.trimmed_ratio, 1e-6, 1.0);
      st.max_distance = s.number("max_distance", st.max_distance, 1e-4, 1e4);
      st.force_4dof = s.flag("force_4dof", st.force_4dof);
      st.max_iterations = s.integer("max_iterations", st.max_iterations, 1, 100000);
      s.finish();
      c.coarse_stages.push_back(st);
    }
  }
  register_section.finish();
  return c;
}

namespace {
IcpConfig stage_config(const IcpConfig& chain, const CoarseStage& s) {
  IcpConfig c = chain;
  c.trimmed_ratio = s.trimmed_ratio;
  c.matcher.max_distance = s.max_distance;
  c.error_minimizer.force_4dof = s.force_4dof;
  c.transformation_checkers.max_iterations = s.max_iterations;
  return c;
}
}  // namespace

StandaloneRegistration::StandaloneRegistration(StandaloneConfig config) : config_(std::move(config)), chain_(config_.chain) {
  for (const auto& s : config_.coarse_stages) coarse_.emplace_back(stage_config(config_.chain, s));
}

void StandaloneRegistration::set_reference(PointCloud reference) {
  chain_.set_reference(std::move(reference));
  // One prepared reference (kd-tree, normals) serves every stage.
  for (auto& c : coarse_) c.set_reference(chain_.shared_reference());
}

void StandaloneRegistration::set_tracing(bool on) {
  chain_.set_tracing(on);
  for (auto& c : coarse_) c.set_tracing(on);
}

StandaloneResult StandaloneRegistration::register_reading(const PointCloud& reading, const Isometry3& initial) {
  const auto t0 = std::chrono::steady_clock::now();
  StandaloneResult out;
  const PointCloud filtered = filtered_points(config_.chain.reading_filters, reading);
  Isometry3 T = initial;
  for (size_t i = 0; i < coarse_.size(); ++i) {
    IcpResult r = coarse_[i].register_filtered(filtered, T);
    out.total_iterations += r.iterations;
    out.stage_names.push_back(config_.coarse_stages[i].name);
    // A failed coarse stage does not abort: the chain still runs from the last usable estimate.
    if (r.usable()) T = r.transform;
    out.stages.push_back(std::move(r));
  }
  out.final_stage = chain_.register_filtered(filtered, T);
  out.total_iterations += out.final_stage.iterations;
  out.stage_names.push_back("chain");
  out.stages.push_back(out.final_stage);
  out.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace wiln::registration
