#pragma once
// Registration of a pair without a high-rate prior (`wiln register`, offline map building): optional coarse
// stages run before the Table 1 chain, which always runs last, unchanged. In teach and repeat the 100 Hz
// prior starts ICP within centimetres of the answer and no coarse stage is used; a standalone pair can start
// half a metre or more away, where the trimmed filter at η_d = 0.7 can stall (docs/registration.md,
// "The η_d = 0.7 stall").
#include <string>
#include <vector>

#include "wiln/registration/icp.hpp"

namespace wiln::registration {

// What a coarse stage changes relative to the chain; everything else is the chain's.
struct CoarseStage {
  std::string name = "coarse";
  double trimmed_ratio = 0.95;
  double max_distance = 2.0;
  bool force_4dof = false;
  int max_iterations = 40;
};

struct StandaloneConfig {
  IcpConfig chain;
  std::vector<CoarseStage> coarse_stages;
};

// `registration` is the chain's section; `register_section` lists the coarse stages:
//   register: { coarse_stages: [ {name: coarse, trimmed_ratio: 0.95, max_distance: 2.0, force_4dof: false} ] }
// Absent `register` section: one default coarse stage (CoarseStage{}).
StandaloneConfig read_standalone_config(config::Section registration, config::Section register_section);

struct StandaloneResult {
  std::vector<IcpResult> stages;  // coarse stages, then the chain
  std::vector<std::string> stage_names;
  IcpResult final_stage;
  int total_iterations = 0;
  double time_ms = 0;  // all stages, without reference preparation
};

class StandaloneRegistration {
 public:
  explicit StandaloneRegistration(StandaloneConfig config);
  void set_reference(PointCloud reference);
  void set_tracing(bool on);
  StandaloneResult register_reading(const PointCloud& reading, const Isometry3& initial);

 private:
  StandaloneConfig config_;
  Icp chain_;
  std::vector<Icp> coarse_;
};

}  // namespace wiln::registration
