#pragma once
// Every setting of the teach and repeat pipelines, read from one configuration document (config/wiln.yaml):
// `registration` (Table 1 ICP chain), `prior` (§3.1), `mapping` (§3.3), `path_following` (§3.5, Table 1),
// `teach` (reference path recording, d_ref) and `repeat` (initialization and localization checks).
#include <string>

#include "wiln/control/oe_controller.hpp"
#include "wiln/control/reference_path_recorder.hpp"
#include "wiln/core/config.hpp"
#include "wiln/mapping/mapping_config.hpp"
#include "wiln/store/map_database.hpp"
#include "wiln/teach_repeat/localizer.hpp"

namespace wiln::teach_repeat {

struct RepeatOptions {
  // Initialization (issue 6, report §5.3 Fig. 18): the first `init_sweeps` registrations from the
  // operator-given pose must all be accepted; `init_attempts` sweeps without that many consecutive acceptances
  // refuse the start.
  int init_sweeps = 3;
  int init_attempts = 20;
  // A localization failure stops the robot at once. While stopped it keeps localizing; `recover_sweeps`
  // consecutive accepted sweeps within `recover_timeout` resume on its own (recorded as a stop, not an
  // intervention); otherwise an operator must intervene.
  int recover_sweeps = 3;
  double recover_timeout = 3.0;  // s
  LocalizationChecks checks;
};

struct PipelineConfig {
  LocalizerConfig localizer;            // prior + registration + checks used in teach
  mapping::MappingConfig mapping;
  control::RecorderConfig recorder;
  control::ControllerConfig controller;
  RepeatOptions repeat;
  store::StoreOptions store;            // the map database's `store:` section
  std::string yaml;                     // the document it was read from (saved with the map)
};

// Reads and checks every section (unknown keys are errors). Empty path: built-in defaults.
PipelineConfig load_pipeline_config(const std::string& path);
PipelineConfig read_pipeline_config(const config::Document& document, const std::string& yaml_text);

}  // namespace wiln::teach_repeat
