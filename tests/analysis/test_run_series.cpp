// RunSeries: validation, the summary statistics, summary.json, and the CSV round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "mini_parsers.hpp"
#include "test_support.hpp"
#include "wiln/analysis/run_series.hpp"
#include "wiln/core/error.hpp"

using namespace wiln;
using namespace wiln::analysis;
using namespace wiln::analysis::test;

namespace {
std::filesystem::path temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("wiln_analysis_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// 1000 sweeps at 10 Hz over 150 m, cross-track i/1000 m, localization error known on even sweeps only.
RunSeries example() {
  RunSeries s;
  s.run_id = "R9";
  s.path = "B'";
  s.condition = "snowstorm";
  for (int i = 0; i < 1000; ++i) {
    SweepRecord r;
    r.t = 10.0 + 0.1 * i;
    r.distance = 0.15 * i;
    r.cross_track = i / 1000.0;
    r.heading_error = (i % 2 ? -1 : 1) * 0.01;
    r.localization_error = i % 2 == 0 ? 0.002 * i : kUnknown;
    r.icp_iterations = 5 + i % 7;
    r.icp_residual = 0.03;
    r.icp_overlap = 0.9;
    r.processing_ms = 20.0 + (i % 100);
    s.add(r);
  }
  s.add_intervention("localization_failure", 42.0);
  s.add_intervention("battery \"outage\"\n(R7)", 120.5);
  s.collisions = 1;
  s.completed = false;
  return s;
}
}  // namespace

TEST(RunSeries, SummaryHoldsTheReportStatistics) {
  const RunSummary s = example().summary();
  EXPECT_EQ(s.sweeps, 1000);
  EXPECT_DOUBLE_EQ(s.duration_s, 99.9);
  EXPECT_DOUBLE_EQ(s.distance_m, 0.15 * 999);
  EXPECT_DOUBLE_EQ(s.cross_track_median_m, 0.4995);
  EXPECT_DOUBLE_EQ(s.cross_track_max_m, 0.999);
  EXPECT_DOUBLE_EQ(s.heading_error_median_rad, 0.01);
  // Localization error 0, 0.004, …, 1.996 (500 values): median 0.998, p95 = 0.002·(0.95·499·2) = 1.8962.
  EXPECT_NEAR(s.localization_error_median_m, 0.998, 1e-12);
  EXPECT_NEAR(s.localization_error_p95_m, 0.004 * 0.95 * 499, 1e-12);
  EXPECT_DOUBLE_EQ(s.localization_error_max_m, 1.996);
  EXPECT_DOUBLE_EQ(s.processing_ms_median, 69.5);
  EXPECT_NEAR(s.processing_ms_p99, 20 + 98 + 0.01 * 0, 0.02);  // 99th percentile of 20..119 (×10)
  ASSERT_EQ(s.interventions.size(), 2u);
  EXPECT_TRUE(s.interventions[0].is_localization_failure());
  EXPECT_FALSE(s.interventions[1].is_localization_failure());
}

TEST(RunSeries, RejectsBadRecords) {
  RunSeries s;
  s.run_id = "R1";
  s.add({0.0, 0.0});
  EXPECT_THROW(s.add({0.0, 1.0}), Error);                       // same time
  EXPECT_THROW(s.add({-1.0, 1.0}), Error);                      // earlier
  EXPECT_THROW(s.add({1.0, -0.5}), Error);                      // distance decreases
  EXPECT_THROW(s.add({std::nan(""), 1.0}), Error);
  EXPECT_THROW(s.add({1.0, std::numeric_limits<double>::infinity()}), Error);
  SweepRecord neg{1.0, 1.0};
  neg.cross_track = -0.1;
  EXPECT_THROW(s.add(neg), Error);
  EXPECT_THROW(s.add_intervention("", 1.0), Error);
  EXPECT_THROW(s.add_intervention("x", std::nan("")), Error);
  EXPECT_EQ(s.records.size(), 1u);
  // An empty run summarizes to unknowns, not to garbage.
  const RunSummary e = RunSeries{}.summary();
  EXPECT_EQ(e.sweeps, 0);
  EXPECT_TRUE(std::isnan(e.cross_track_median_m));
  EXPECT_NO_THROW(parse_json(summary_json(e)));
}

TEST(RunSeries, SummaryJsonIsValidAndComplete) {
  const RunSummary s = example().summary();
  const auto dir = temp_dir("json");
  const auto file = dir / "summary.json";
  write_summary_json(file, s);
  const Json j = parse_json(slurp(file));
  ASSERT_EQ(j.type, Json::Object);
  for (const char* key : {"distance_m", "completed", "interventions", "collisions", "cross_track_median_m",
                          "cross_track_max_m", "localization_error_median_m", "localization_error_p95_m",
                          "localization_error_max_m", "processing_ms_median", "processing_ms_p99"})
    EXPECT_TRUE(j.fields.count(key)) << key;
  EXPECT_DOUBLE_EQ(j.at("distance_m").num, s.distance_m);  // shortest round-trip numbers
  EXPECT_EQ(j.at("completed").type, Json::Bool);
  EXPECT_FALSE(j.at("completed").b);
  EXPECT_EQ(j.at("collisions").num, 1);
  EXPECT_DOUBLE_EQ(j.at("localization_error_p95_m").num, s.localization_error_p95_m);
  EXPECT_EQ(j.at("path").str, "B'");
  const Json& iv = j.at("interventions");
  ASSERT_EQ(iv.items.size(), 2u);
  EXPECT_EQ(iv.items[0].at("cause").str, "localization_failure");
  EXPECT_EQ(iv.items[1].at("cause").str, "battery \"outage\"\n(R7)");  // escaped and read back
  EXPECT_EQ(iv.items[1].at("distance_m").num, 120.5);
  // Localization stops, recovered or not, in the same form; an empty list when there were none.
  EXPECT_EQ(j.at("localization_stops").type, Json::Array);
  EXPECT_TRUE(j.at("localization_stops").items.empty());
  RunSeries with_stops = example();
  with_stops.add_localization_stop("deskew: no pose at t = 5.1", 42.25);
  EXPECT_THROW(with_stops.add_localization_stop("", 1.0), Error);
  EXPECT_THROW(with_stops.add_localization_stop("x", std::nan("")), Error);
  const Json js = parse_json(summary_json(with_stops.summary()));
  ASSERT_EQ(js.at("localization_stops").items.size(), 1u);
  EXPECT_EQ(js.at("localization_stops").items[0].at("cause").str, "deskew: no pose at t = 5.1");
  EXPECT_EQ(js.at("localization_stops").items[0].at("distance_m").num, 42.25);
  EXPECT_EQ(js.at("interventions").items.size(), 2u);
  // Unknown statistics are null (JSON has no NaN).
  RunSummary u = s;
  u.localization_error_max_m = kUnknown;
  EXPECT_EQ(parse_json(summary_json(u)).at("localization_error_max_m").type, Json::Null);
  // Atomic write: no temporary file left beside it.
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}

TEST(RunSeries, JsonStringEscaping) {
  EXPECT_EQ(json_string("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(json_string(std::string("x\x01y\x1fz", 5)), "\"x\\u0001y\\u001fz\"");
  EXPECT_EQ(json_string("tab\there"), "\"tab\\there\"");
  EXPECT_EQ(json_string("neige ❄"), "\"neige ❄\"");
  const std::string nasty = "\"}\n{\\\b\f\r\x7f";
  EXPECT_EQ(parse_json(json_string(nasty)).str, nasty);
  // Bytes that are not UTF-8 (a Latin-1 "é", a truncated sequence, an overlong form, a surrogate) would make the
  // file invalid JSON: each becomes U+FFFD; well-formed multi-byte characters around them pass through.
  EXPECT_EQ(json_string("caf\xe9"), "\"caf\\ufffd\"");
  EXPECT_EQ(json_string("\xe2\x9d"), "\"\\ufffd\\ufffd\"");
  EXPECT_EQ(json_string("\xc0\xaf"), "\"\\ufffd\\ufffd\"");
  EXPECT_EQ(json_string("\xed\xa0\x80"), "\"\\ufffd\\ufffd\\ufffd\"");
  EXPECT_EQ(json_string("\xf0\x9f\x8c\xb2 \xe9 \xe2\x9d\x84"), "\"\xf0\x9f\x8c\xb2 \\ufffd \xe2\x9d\x84\"");
}

TEST(RunSeries, CsvRoundTripAndErrors) {
  const RunSeries s = example();
  const auto dir = temp_dir("csv");
  const auto file = dir / "R9.csv";
  write_series_csv(file, s);
  const RunSeries r = read_series_csv(file);
  ASSERT_EQ(r.records.size(), s.records.size());
  for (std::size_t i = 0; i < s.records.size(); ++i) {
    const auto &a = s.records[i], &b = r.records[i];
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.distance, b.distance);
    EXPECT_EQ(a.cross_track, b.cross_track);
    EXPECT_EQ(std::isnan(a.localization_error), std::isnan(b.localization_error));
    if (!std::isnan(a.localization_error)) {
      EXPECT_EQ(a.localization_error, b.localization_error);
    }
    EXPECT_EQ(a.icp_iterations, b.icp_iterations);
    EXPECT_EQ(a.processing_ms, b.processing_ms);
  }
  EXPECT_EQ(r.run_id, "R9");
  // Overwriting is atomic too (no temporary left).
  write_series_csv(file, r);
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);

  auto error_of = [&](const std::string& content) {
    const auto f = dir / "bad.csv";
    std::ofstream(f, std::ios::binary) << content;
    try {
      read_series_csv(f);
    } catch (const FileError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string text = slurp(file);
  const std::string header = text.substr(0, text.find('\n') + 1);
  // Truncated last line (a run killed while writing, without the atomic writer).
  const std::string truncated = text.substr(0, text.size() - 30);
  EXPECT_NE(error_of(truncated).find("line 1001"), std::string::npos) << error_of(truncated);
  EXPECT_NE(error_of("t,x\n1,2\n").find("line 1: header"), std::string::npos);
  EXPECT_NE(error_of(header + "1,2,3,4,5,6,7,8,abc,nan,1,nan,nan\n").find("field 9 is not a number"), std::string::npos);
  EXPECT_NE(error_of(header + "1,2,3,4,5,6.5,7,8,9,nan,1,nan,nan\n").find("icp_iterations"), std::string::npos);
  EXPECT_NE(error_of(header + "1,2,3,4,5,6,7,8,9,nan,2,nan,nan\n").find("accepted"), std::string::npos);
  EXPECT_NE(error_of(header + "1,2,3,4,5,6,7,8,9\n").find("9 fields, expected 13"), std::string::npos);
  EXPECT_NE(error_of(header + "2,0,nan,nan,nan,-1,nan,nan,nan,nan,-1,nan,nan\n1,0,nan,nan,nan,-1,nan,nan,nan,nan,-1,nan,nan\n")
                .find("line 3"),
            std::string::npos);
  EXPECT_NE(error_of("").find("empty"), std::string::npos);
  EXPECT_THROW(read_series_csv(dir / "missing.csv"), FileError);
  EXPECT_THROW(write_series_csv(dir / "no_such_dir" / "x.csv", s), FileError);
  std::filesystem::remove_all(dir);
}
