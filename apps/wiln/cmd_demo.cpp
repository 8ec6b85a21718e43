// `wiln demo`: the whole WILN system in the simulated boreal forest, on a built-in default (issue 6).
// Teaches paths C and A, repeats each in clear weather, in snowfall, and two simulated days later after snow
// accumulation, then prints a table in the form of the report's Table 2 and plots the cross-track error
// against distance in the form of its Fig. 11. `--full` runs the report's campaign (3 teaches, 14 repeats).
// By default each teach stops after `--teach-seconds` (50 s: ≈ 57 m of each path) so that the whole demo fits in
// ≈ 5 minutes on two cores at the pipeline's present cost (docs/teach_repeat.md); 0 teaches whole paths.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "wiln/analysis/cross_track_plot.hpp"
#include "wiln/analysis/run_table.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/closed_loop/closed_loop.hpp"
#include "wiln/core/error.hpp"
#include "wiln/sim/scene.hpp"
#include "wiln/sim/world_io.hpp"
#include "wiln/teach_repeat/pipeline_config.hpp"

namespace fs = std::filesystem;

namespace {

struct DemoArgs {
  std::string out = "wiln-demo", config;
  std::uint64_t seed = 1;
  bool full = false, quiet = false;
  int jobs = 0;
  double teach_seconds = -1;  // < 0: the default (50 s, or whole paths with --full)
};

struct Job {
  Job(std::string id_, bool teach_, std::string path_, bool from_end_, std::string precipitation_, double days_after_,
      std::string after_, double weight_)
      : id(std::move(id_)), teach(teach_), path(std::move(path_)), from_end(from_end_),
        precipitation(std::move(precipitation_)), days_after(days_after_), after(std::move(after_)), weight(weight_) {}
  std::string id;       // run id (Table 2's first column)
  bool teach = false;
  std::string path;     // A, B, C
  bool from_end = false;
  std::string precipitation = "clear";
  double days_after = 0;
  std::string after;    // the teach this repeat needs
  double weight = 1;    // expected simulated seconds (progress and scheduling)
  // filled when run
  bool done = false, failed = false, running = false;
  std::string error;
  wiln::closed_loop::RunOutcome outcome;
  double progress = 0;
};

// `taught`: metres each teach covers (the whole path when it is longer).
std::vector<Job> default_jobs(const wiln::sim::World& w, double taught) {
  const double a = std::min(taught, w.paths.drive_path("A").length()),
               c = std::min(taught, w.paths.drive_path("C").length());
  const double teach_v = 1.1, repeat_v = 1.4;
  std::vector<Job> j;
  j.emplace_back("TA", true, "A", false, "clear", 0, "", a / teach_v);
  j.emplace_back("TC", true, "C", false, "clear", 0, "", c / teach_v);
  j.emplace_back("R1", false, "A", false, "clear", 0, "TA", a / repeat_v);
  j.emplace_back("R2", false, "A", false, "snowfall", 0, "TA", a / repeat_v);
  j.emplace_back("R3", false, "A", false, "clear", 2, "TA", a / repeat_v);
  j.emplace_back("R4", false, "C", false, "clear", 0, "TC", c / repeat_v);
  j.emplace_back("R5", false, "C", false, "snowfall", 0, "TC", c / repeat_v);
  j.emplace_back("R6", false, "C", false, "clear", 2, "TC", c / repeat_v);
  return j;
}

// The report's campaign (Table 2): weather and elapsed time since each path's teach; A'/B' start at the cabin.
// (The report taught B from the cabin; here every path is taught from its garage end, and B' is B's reverse.)
std::vector<Job> full_jobs(const wiln::sim::World& w) {
  const double a = w.paths.drive_path("A").length(), b = w.paths.drive_path("B").length(),
               c = w.paths.drive_path("C").length();
  auto len = [&](const std::string& p) { return p == "A" ? a : p == "B" ? b : c; };
  std::vector<Job> j;
  for (const char* p : {"A", "B", "C"}) j.emplace_back(std::string("T") + p, true, p, false, "clear", 0, "", len(p) / 1.1);
  struct R { const char* id; const char* path; bool rev; const char* wx; double hours; };
  const R runs[] = {{"R1", "C", false, "rain", 27.3},      {"R2", "B", false, "rain", 46.4},
                    {"R3", "A", true, "rain", 28.0},       {"R4", "A", false, "rain", 33.6},
                    {"R5", "B", true, "rain", 53.5},       {"R6", "B", false, "rain", 54.3},
                    {"R7", "A", true, "rain", 35.7},       {"R8", "A", false, "snowfall", 46.3},
                    {"R9", "B", true, "snowfall", 66.7},   {"R10", "C", false, "snowfall", 51.6},
                    {"R11", "B", false, "snowfall", 74.5}, {"R12", "A", true, "snowfall", 56.2},
                    {"R13", "A", false, "clear", 67.8},    {"R14", "B", true, "clear", 87.7}};
  for (const auto& r : runs)
    j.emplace_back(r.id, false, r.path, r.rev, r.wx, r.hours / 24.0, std::string("T") + r.path, len(r.path) / 1.4);
  return j;
}

std::string condition(const Job& j) {
  std::string c = j.precipitation;
  if (j.days_after > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, ", +%.1f days", j.days_after);
    c += buf;
  }
  return c;
}

int run_demo(const DemoArgs& a) {
  const auto pipeline = wiln::teach_repeat::load_pipeline_config(a.config);
  const fs::path out = a.out;
  fs::create_directories(out);
  const fs::path db = out / "maps.db";
  if (fs::exists(db)) {
    fs::remove(db);
    fs::remove(fs::path(db.string() + "-wal"));
    fs::remove(fs::path(db.string() + "-shm"));
  }
  wiln::sim::SimConfig base = wiln::sim::read_sim_config(wiln::config::Section(YAML::Node(), "sim"));
  if (!a.quiet) std::fprintf(stderr, "wiln demo: generating the forest (world seed %llu)...\n",
                             static_cast<unsigned long long>(a.seed));
  const wiln::sim::World world = wiln::sim::generate_world(base.world, a.seed);
  wiln::sim::save_world(world, out / "world");
  auto scene = std::make_shared<const wiln::sim::Scene>(world);
  const double teach_seconds = a.teach_seconds >= 0 ? a.teach_seconds : (a.full ? 0.0 : 50.0);
  std::vector<Job> jobs = a.full ? full_jobs(world) : default_jobs(world, teach_seconds > 0 ? 1.15 * teach_seconds : 1e9);
  if (!a.quiet && teach_seconds > 0)
    std::fprintf(stderr, "wiln demo: each teach drives %.0f s of its path (≈ %.0f m); --teach-seconds 0 teaches whole "
                         "paths (hours at the present cost)\n", teach_seconds, 1.15 * (teach_seconds - 2));

  std::mutex m;
  std::condition_variable cv;
  double total_weight = 0;
  for (const auto& j : jobs) total_weight += j.weight;
  wiln::cli::ProgressBar bar(a.quiet);
  auto report = [&] {  // with m held
    double doneweight = 0;
    std::string running;
    for (const auto& j : jobs) {
      doneweight += j.weight * (j.done ? 1.0 : j.progress);
      if (j.running) running += (running.empty() ? "" : ", ") + j.id + " " + std::to_string(int(100 * j.progress)) + "%";
    }
    bar.update(doneweight / total_weight, running);
  };

  auto worker = [&] {
    for (;;) {
      Job* job = nullptr;
      {
        std::unique_lock lock(m);
        for (;;) {
          bool pending = false;
          for (auto& j : jobs) {
            if (j.done || j.running) continue;
            pending = true;
            const Job* dep = nullptr;
            for (const auto& d : jobs)
              if (d.id == j.after) dep = &d;
            if (dep && !dep->done) continue;
            job = &j;
            break;
          }
          if (job || !pending) break;
          cv.wait(lock);
        }
        if (!job) return;
        job->running = true;
      }
      try {
        const Job* dep = nullptr;
        for (const auto& d : jobs)
          if (d.id == job->after) dep = &d;
        if (dep && dep->failed) throw wiln::Error("its teach " + dep->id + " failed");
        wiln::sim::SimConfig sc = base;
        sc.weather.precipitation = job->precipitation;
        auto progress = [&, job](double f, const std::string&) {
          std::lock_guard lock(m);
          job->progress = f;
          report();
        };
        const bool same_world = job->days_after == 0;
        if (job->teach) {
          wiln::closed_loop::TeachRunOptions o;
          o.path = job->path;
          o.db = db;
          o.map_name = job->path;
          o.out = out / "runs" / job->id;
          o.progress = progress;
          o.duration = teach_seconds;
          job->outcome = wiln::closed_loop::run_teach(world, sc, pipeline, o, same_world ? scene : nullptr);
        } else {
          wiln::closed_loop::RepeatRunOptions o;
          o.db = db;
          o.map_name = job->path;
          o.from_end = job->from_end;
          o.days_after = job->days_after;
          o.seed = 100 + static_cast<std::uint64_t>(&*job - &jobs[0]);
          o.out = out / "runs" / job->id;
          o.progress = progress;
          job->outcome = wiln::closed_loop::run_repeat(world, sc, pipeline, o, same_world ? scene : nullptr);
        }
      } catch (const std::exception& e) {
        std::lock_guard lock(m);
        job->failed = true;
        job->error = e.what();
      }
      std::lock_guard lock(m);
      job->running = false;
      job->done = true;
      report();
      cv.notify_all();
    }
  };
  const int n = a.jobs > 0 ? a.jobs : std::max(1u, std::min(2u, std::thread::hardware_concurrency()));
  std::vector<std::thread> threads;
  for (int k = 0; k < n; ++k) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  bar.done();

  std::vector<wiln::analysis::TableRow> rows;
  std::vector<wiln::analysis::PlotRun> plot;
  bool all_ok = true;
  for (const auto& j : jobs) {
    if (j.failed) {
      std::fprintf(stderr, "wiln demo: run %s failed: %s\n", j.id.c_str(), j.error.c_str());
      all_ok = false;
      continue;
    }
    auto summary = j.outcome.summary;
    summary.run_id = j.id;
    summary.path = j.path + (j.from_end ? "'" : "");
    summary.condition = condition(j);
    rows.push_back(wiln::analysis::table_row(summary));
    if (!j.teach) {
      auto series = j.outcome.series;
      series.run_id = j.id;
      series.path = summary.path;
      plot.push_back(wiln::analysis::plot_run(series));
    }
    if (!j.teach && !j.outcome.summary.completed) all_ok = false;
  }
  std::printf("%s", wiln::analysis::format_table_text(rows).c_str());
  wiln::io::write_text_atomic(out / "table2.md", wiln::analysis::format_table_markdown(rows));
  wiln::analysis::write_cross_track_svg(out / "cross_track.svg", plot);
  std::printf("\nrun folders: %s/runs/<id>; table: %s/table2.md; Fig. 11-style plot: %s/cross_track.svg\n",
              out.string().c_str(), out.string().c_str(), out.string().c_str());
  return all_ok ? 0 : 1;
}

const wiln::cli::Registrar reg{{"demo", [](CLI::App& app, int& exit_code) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* c = app.add_subcommand(
      "demo", "Teach paths C and A in the simulated forest, repeat each in clear weather, snowfall and after 2 days of "
              "accumulation; print a Table 2 and plot a Fig. 11");
  c->add_option("--out", a->out, "output folder (world, maps.db, runs/, table2.md, cross_track.svg)");
  c->add_option("--seed", a->seed, "world seed");
  c->add_option("--config", a->config, "wiln YAML configuration (defaults: config/wiln.yaml)");
  c->add_flag("--full", a->full, "the report's whole campaign: 3 teaches, 14 repeats (18.8 km)");
  c->add_option("--teach-seconds", a->teach_seconds,
                "stop each teach after S simulated seconds (default 50, ≈ 57 m; 0 = whole paths, the default with --full)")
      ->check(CLI::Range(0.0, 1e6));
  c->add_option("--jobs", a->jobs, "runs in parallel (default: 2, or 1 on a single core)")->check(CLI::Range(1, 64));
  c->add_flag("--quiet", a->quiet, "no progress bar");
  c->callback([a, &exit_code] { exit_code = run_demo(*a); });
}}};

}  // namespace
