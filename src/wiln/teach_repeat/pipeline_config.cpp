#include "wiln/teach_repeat/pipeline_config.hpp"

#include <fstream>
#include <sstream>

#include "wiln/core/error.hpp"
#include "wiln/store/store_config.hpp"

namespace wiln::teach_repeat {

namespace {
RepeatOptions read_repeat(config::Section s) {
  RepeatOptions r;
  r.init_sweeps = s.integer("init_sweeps", r.init_sweeps, 1, 100);
  r.init_attempts = s.integer("init_attempts", r.init_attempts, 1, 10000);
  r.recover_sweeps = s.integer("recover_sweeps", r.recover_sweeps, 1, 100);
  r.recover_timeout = s.number("recover_timeout", r.recover_timeout, 0.0, 600.0);
  r.checks = read_localization_checks(s.child("localization"));
  s.finish();
  if (r.init_attempts < r.init_sweeps)
    throw ConfigError(s.path() + ".init_attempts (" + std::to_string(r.init_attempts) + ") is below init_sweeps (" +
                      std::to_string(r.init_sweeps) + "): the start could never succeed");
  return r;
}
}  // namespace

PipelineConfig read_pipeline_config(const config::Document& doc, const std::string& yaml_text) {
  PipelineConfig c;
  c.yaml = yaml_text;
  c.localizer.icp = registration::read_icp_config(doc.section("registration"));
  c.localizer.prior = prior::read_prior_config(doc.section("prior"));
  c.mapping = mapping::read_mapping_config(doc.section("mapping"));
  mapping::resolve_shared_parameters(c.mapping, c.localizer.icp);  // r and n_n are one parameter each
  c.controller = control::read_controller_config(doc.section("path_following"));
  {
    config::Section teach = doc.section("teach");
    control::read_recorder_keys(teach, c.recorder);
    c.localizer.checks = read_localization_checks(teach.child("localization"));
    teach.finish();
  }
  c.repeat = read_repeat(doc.section("repeat"));
  c.store = store::read_store_config(doc.section("store"));
  return c;
}

PipelineConfig load_pipeline_config(const std::string& path) {
  std::string text;
  if (!path.empty()) {
    std::ifstream f(path);
    if (!f) throw FileError::whole(path, "cannot open");
    std::ostringstream ss;
    ss << f.rdbuf();
    text = ss.str();
  }
  return read_pipeline_config(config::Document::load(path), text);
}

}  // namespace wiln::teach_repeat
