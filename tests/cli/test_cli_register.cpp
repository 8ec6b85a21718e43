// `wiln register` end to end: the JSON result on the real pair, exit codes and one-line messages on bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "cli_run.hpp"
#include "test_support.hpp"

namespace {

using CliRun = wiln::test::CliOutput;

CliRun run(const std::string& args) { return wiln::test::run_cli(WILN_BINARY, args); }

double json_number(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)");
  std::smatch m;
  if (!std::regex_search(json, m, re)) return std::nan("");
  return std::stod(m[1]);
}

std::filesystem::path temp_file(const std::string& name, const std::string& content) {
  const auto p = std::filesystem::temp_directory_path() / ("wiln_cli_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << content;
  return p;
}

}  // namespace

TEST(CliRegister, JsonOnTheRealPair) {
  WILN_REQUIRE_DATA("small_gicp/source.ply");
  const auto d = wiln::test::data_dir() / "small_gicp";
  const auto cfg = wiln::test::source_dir() / "config" / "wiln.yaml";
  const CliRun r = run("register --json --config " + cfg.string() + " --reading " + (d / "source.ply").string() +
                    " --reference " + (d / "target.ply").string() + " --truth " + (d / "T_target_source.txt").string());
  ASSERT_EQ(r.status, 0) << r.text;
  for (const char* key : {"\"transform\"", "\"converged\": true", "\"stop_reason\": \"converged\"", "\"iterations\"",
                          "\"residual\"", "\"overlap\"", "\"pairs\"", "\"eigenvalues\"", "\"time_ms\"", "\"prep_ms\""})
    EXPECT_NE(r.text.find(key), std::string::npos) << key << " missing in " << r.text;
  EXPECT_LT(json_number(r.text, "error_translation_m"), 0.03);
  EXPECT_LT(json_number(r.text, "error_rotation_deg"), 0.3);
  EXPECT_GT(json_number(r.text, "overlap"), 0.5);
}

TEST(CliRegister, BadInputGivesExitTwoAndOneLine) {
  const auto bad_cloud = temp_file("bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n");
  const auto good = temp_file("good.csv", "x,y,z\n0,0,1\n1,0,1\n0,1,1\n1,1,2\n");
  const auto bad_cfg = temp_file("bad.yaml", "registration:\n  matcher: {knn: 7, maxdist: 2}\n");
  const auto bad_section = temp_file("bad_section.yaml", "registraton: {}\n");

  for (const std::string& args :
       {"register --reading /nonexistent.ply --reference " + good.string(),
        "register --reading " + bad_cloud.string() + " --reference " + good.string(),
        "register --reading " + good.string() + " --reference " + good.string() + " --config " + bad_cfg.string(),
        "register --reading " + good.string() + " --reference " + good.string() + " --config " + bad_section.string(),
        "register --reading " + good.string() + " --reference " + good.string() + " --initial \"1 2 3\"",
        "register --reading " + good.string() + " --reference " + good.string() + " --initial-matrix /nonexistent"}) {
    const CliRun r = run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.text;
    EXPECT_EQ(r.text.rfind("wiln: error: ", 0), 0u) << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << "one line: " << r.text;
  }
  const CliRun cfg = run("register --reading " + good.string() + " --reference " + good.string() + " --config " + bad_cfg.string());
  EXPECT_NE(cfg.text.find("registration.matcher.maxdist"), std::string::npos) << cfg.text;
  const CliRun sec = run("register --reading " + good.string() + " --reference " + good.string() + " --config " + bad_section.string());
  EXPECT_NE(sec.text.find("did you mean 'registration'"), std::string::npos) << sec.text;
  const CliRun missing = run("register --reading " + good.string());
  EXPECT_NE(missing.status, 0);
  for (const auto& p : {bad_cloud, good, bad_cfg, bad_section}) std::filesystem::remove(p);
}

TEST(CliRegister, RegistrationFailureIsExitOne) {
  // Two clouds 1 km apart: no match within d_max, a reported failure, not a transform.
  const auto a = temp_file("a.csv", "0,0,0.5\n1,0,0.5\n0,1,0.5\n1,1,0.7\n2,1,0.5\n2,2,0.9\n");
  const auto b = temp_file("b.csv", "1000,0,0.5\n1001,0,0.5\n1000,1,0.5\n1001,1,0.7\n1002,1,0.5\n1002,2,0.9\n");
  const auto cfg = temp_file("plain.yaml", "registration: {reading_filters: []}\nregister: {coarse_stages: []}\n");
  const CliRun r = run("register --reading " + a.string() + " --reference " + b.string() + " --config " + cfg.string());
  EXPECT_EQ(r.status, 1) << r.text;
  EXPECT_NE(r.text.find("no_matches"), std::string::npos) << r.text;
  for (const auto& p : {a, b, cfg}) std::filesystem::remove(p);
}
