// `wiln map info|export|check`: the map database (report §3.3–3.4, issue 4; docs/store.md). Further `map`
// subcommands register through map_commands.hpp.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "map_commands.hpp"
#include "wiln/core/error.hpp"
#include "wiln/core/io/io.hpp"
#include "wiln/store/cell_codec.hpp"
#include "wiln/store/global_map.hpp"
#include "wiln/store/map_database.hpp"

namespace wiln::cli {
std::vector<Command>& map_registry() {
  static std::vector<Command> r;
  return r;
}
}  // namespace wiln::cli

namespace {

using wiln::store::MapDatabase;

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\r': o += "\\r"; break;
      case '\t': o += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          o += buf;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);  // round-trips any double (Unix times need 16 digits for ms)
  return buf;
}

std::string grouped(std::int64_t v) {  // 6543210 → "6 543 210"
  std::string s = std::to_string(v < 0 ? -v : v), o;
  for (std::size_t n = 0; n < s.size(); ++n) {
    if (n > 0 && (s.size() - n) % 3 == 0) o += ' ';
    o += s[n];
  }
  return (v < 0 ? "-" : "") + o;
}

std::string human_bytes(double b) {
  char buf[32];
  if (b < 1024) std::snprintf(buf, sizeof buf, "%.0f B", b);
  else if (b < 1024.0 * 1024) std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024);
  else if (b < 1024.0 * 1024 * 1024) std::snprintf(buf, sizeof buf, "%.1f MiB", b / 1024 / 1024);
  else std::snprintf(buf, sizeof buf, "%.2f GiB", b / 1024 / 1024 / 1024);
  return buf;
}

std::string key_text(const wiln::store::CellKey& k) {
  return "(" + std::to_string(k.i) + "," + std::to_string(k.j) + "," + std::to_string(k.k) + ")";
}

std::uintmax_t disk_bytes(const std::filesystem::path& db) {
  std::uintmax_t total = 0;
  for (const char* suffix : {"", "-wal"}) {  // -shm is an index rebuilt from the log, not data
    std::error_code ec;
    std::filesystem::path p = db;
    p += suffix;
    const auto s = std::filesystem::file_size(p, ec);
    if (!ec) total += s;
  }
  return total;
}

// ——— info ——————————————————————————————————————————————————————————————————————————————————————————————————

struct InfoArgs {
  std::string db, map;
  bool json = false, config = false;
};

struct MapDetail {
  wiln::store::MapInfo info;
  std::vector<wiln::store::TrajectoryInfo> trajectories;
  std::vector<wiln::store::CellEntry> cells;
  std::vector<wiln::Descriptor> descriptors;  // of the first cell (data empty)
  int floats_per_point = 3;
};

MapDetail detail_of(const MapDatabase& db, const std::string& map, bool with_cells) {
  MapDetail d;
  d.info = db.info(map);
  d.trajectories = db.trajectory_infos(map);
  if (with_cells) {
    d.cells = db.cell_entries(map);
    if (!d.cells.empty()) {
      const auto first = db.read_cell(map, d.cells.front().key);
      if (first)
        for (const auto& desc : first->descriptors()) {
          d.descriptors.push_back({desc.name, Eigen::MatrixXf(desc.dim(), 0), desc.is_direction});
          d.floats_per_point += desc.dim();
        }
    }
  }
  return d;
}

void print_map_json(std::ostream& o, const MapDetail& d, bool detail) {
  const auto& mi = d.info;
  o << "{\"name\": " << json_string(mi.name) << ", \"created_utc\": " << json_string(mi.created_utc)
    << ", \"cell_size\": " << json_number(mi.metadata.cell_size) << ", \"sensor\": " << json_string(mi.metadata.sensor)
    << ", \"cells\": " << mi.cells << ", \"points\": " << mi.points << ", \"bytes\": " << mi.bytes
    << ", \"metadata\": {";
  bool first = true;
  for (const auto& [k, v] : mi.metadata.extra) {
    o << (first ? "" : ", ") << json_string(k) << ": " << json_string(v);
    first = false;
  }
  o << "}, \"trajectories\": [";
  for (std::size_t n = 0; n < d.trajectories.size(); ++n) {
    const auto& t = d.trajectories[n];
    o << (n ? ", " : "") << "{\"name\": " << json_string(t.name) << ", \"poses\": " << t.poses
      << ", \"length_m\": " << json_number(t.length) << ", \"t_start\": " << json_number(t.t_start)
      << ", \"t_end\": " << json_number(t.t_end) << ", \"segments\": " << t.segments << "}";
  }
  o << "]";
  if (detail) {
    o << ", \"config_yaml\": " << json_string(mi.metadata.config_yaml);
    if (!d.cells.empty()) {
      wiln::store::CellKey lo = d.cells.front().key, hi = lo;
      Eigen::AlignedBox3f box;
      for (const auto& c : d.cells) {
        lo = {std::min(lo.i, c.key.i), std::min(lo.j, c.key.j), std::min(lo.k, c.key.k)};
        hi = {std::max(hi.i, c.key.i), std::max(hi.j, c.key.j), std::max(hi.k, c.key.k)};
        box.extend(c.box);
      }
      o << ", \"cell_keys\": {\"min\": [" << lo.i << ", " << lo.j << ", " << lo.k << "], \"max\": [" << hi.i << ", "
        << hi.j << ", " << hi.k << "]}, \"extent\": {\"min\": [" << json_number(box.min().x()) << ", "
        << json_number(box.min().y()) << ", " << json_number(box.min().z()) << "], \"max\": ["
        << json_number(box.max().x()) << ", " << json_number(box.max().y()) << ", " << json_number(box.max().z())
        << "]}";
    }
    o << ", \"descriptors\": [";
    for (std::size_t n = 0; n < d.descriptors.size(); ++n)
      o << (n ? ", " : "") << "{\"name\": " << json_string(d.descriptors[n].name) << ", \"dim\": "
        << d.descriptors[n].dim() << ", \"direction\": " << (d.descriptors[n].is_direction ? "true" : "false") << "}";
    o << "]";
  }
  o << "}";
}

void print_trajectories(const MapDetail& d, const char* indent) {
  if (d.trajectories.empty()) {
    std::printf("%strajectories: none\n", indent);
    return;
  }
  for (const auto& t : d.trajectories)
    std::printf("%strajectory '%s': %s poses, %.1f m, t %.3f .. %.3f s, %d segment%s\n", indent, t.name.c_str(),
                grouped(t.poses).c_str(), t.length, t.t_start, t.t_end, t.segments, t.segments == 1 ? "" : "s");
}

int run_info(const InfoArgs& a) {
  const MapDatabase db(a.db, MapDatabase::Access::ReadOnly);
  const MapDatabase::ReadSnapshot snapshot(db);
  const auto fi = db.file_info();
  if (a.map.empty()) {
    const auto maps = db.maps();
    if (a.json) {
      std::ostringstream o;
      o << "{\"file\": " << json_string(a.db) << ", \"format_version\": " << fi.format_version
        << ", \"created_utc\": " << json_string(fi.created_utc) << ", \"created_by\": " << json_string(fi.created_by)
        << ", \"disk_bytes\": " << disk_bytes(a.db) << ", \"maps\": [";
      for (std::size_t n = 0; n < maps.size(); ++n) {
        o << (n ? ", " : "");
        print_map_json(o, detail_of(db, maps[n].name, false), false);
      }
      o << "]}\n";
      std::cout << o.str();
      return 0;
    }
    std::printf("%s: wiln map database, format %d, created %s by %s, %s on disk, %zu map%s\n", a.db.c_str(),
                fi.format_version, fi.created_utc.c_str(), fi.created_by.c_str(), human_bytes(double(disk_bytes(a.db))).c_str(),
                maps.size(), maps.size() == 1 ? "" : "s");
    for (const auto& m : maps) {
      const MapDetail d = detail_of(db, m.name, false);
      std::printf("map '%s': %s cells, %s points, %s, cell %.3g m, created %s\n", m.name.c_str(),
                  grouped(m.cells).c_str(), grouped(m.points).c_str(), human_bytes(double(m.bytes)).c_str(),
                  m.metadata.cell_size, m.created_utc.c_str());
      print_trajectories(d, "  ");
    }
    return 0;
  }
  const MapDetail d = detail_of(db, a.map, true);
  const auto& mi = d.info;
  if (a.json) {
    std::ostringstream o;
    print_map_json(o, d, true);
    std::cout << o.str() << "\n";
    return 0;
  }
  std::printf("map '%s' in %s\n", mi.name.c_str(), a.db.c_str());
  std::printf("  created      %s\n", mi.created_utc.c_str());
  std::printf("  sensor       %s\n", mi.metadata.sensor.empty() ? "(not recorded)" : mi.metadata.sensor.c_str());
  std::printf("  cell size    %.6g m\n", mi.metadata.cell_size);
  if (d.cells.empty()) {
    std::printf("  cells        none\n");
  } else {
    wiln::store::CellKey lo = d.cells.front().key, hi = lo;
    Eigen::AlignedBox3f box;
    for (const auto& c : d.cells) {
      lo = {std::min(lo.i, c.key.i), std::min(lo.j, c.key.j), std::min(lo.k, c.key.k)};
      hi = {std::max(hi.i, c.key.i), std::max(hi.j, c.key.j), std::max(hi.k, c.key.k)};
      box.extend(c.box);
    }
    std::printf("  cells        %s, keys i %d..%d, j %d..%d, k %d..%d\n", grouped(mi.cells).c_str(), lo.i, hi.i, lo.j,
                hi.j, lo.k, hi.k);
    std::printf("  extent       x %.2f .. %.2f, y %.2f .. %.2f, z %.2f .. %.2f m\n", box.min().x(), box.max().x(),
                box.min().y(), box.max().y(), box.min().z(), box.max().z());
    const double raw = 4.0 * d.floats_per_point * static_cast<double>(mi.points);
    std::printf("  points       %s\n", grouped(mi.points).c_str());
    std::printf("  stored       %s compressed, %.2f bytes/point (raw %d, ratio %.2f)\n", human_bytes(double(mi.bytes)).c_str(),
                mi.points ? double(mi.bytes) / double(mi.points) : 0.0, 4 * d.floats_per_point,
                mi.bytes ? raw / double(mi.bytes) : 0.0);
    std::string desc;
    for (const auto& x : d.descriptors)
      desc += (desc.empty() ? "" : ", ") + x.name + " (" + std::to_string(x.dim()) + (x.is_direction ? ", direction)" : ")");
    std::printf("  descriptors  %s (cell %s)\n", desc.empty() ? "none" : desc.c_str(), key_text(d.cells.front().key).c_str());
  }
  for (const auto& [k, v] : mi.metadata.extra) std::printf("  metadata     %s = %s\n", k.c_str(), v.c_str());
  const auto lines = std::count(mi.metadata.config_yaml.begin(), mi.metadata.config_yaml.end(), '\n');
  if (a.config) {
    std::printf("  config:\n%s%s", mi.metadata.config_yaml.c_str(),
                !mi.metadata.config_yaml.empty() && mi.metadata.config_yaml.back() != '\n' ? "\n" : "");
  } else {
    std::printf("  config       %s\n",
                mi.metadata.config_yaml.empty() ? "(not recorded)"
                                                : (std::to_string(lines) + " lines (--config prints it)").c_str());
  }
  print_trajectories(d, "  ");
  return 0;
}

// ——— export ————————————————————————————————————————————————————————————————————————————————————————————————

struct ExportArgs {
  std::string db, map, format, out, region;
};

int run_export(const ExportArgs& a) {
  std::string format = a.format;
  std::filesystem::path out = a.out;
  if (!out.empty()) {
    std::string ext = out.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext != ".ply" && ext != ".pcd")
      throw wiln::Error("--out " + a.out + ": the file name must end in .ply or .pcd");
    if (!format.empty() && "." + format != ext)
      throw wiln::Error("--format " + format + " and --out " + a.out + " disagree");
    format = ext.substr(1);
  } else {
    if (format.empty()) format = "ply";
    std::string base = a.map;
    for (char& c : base)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
    out = base + "." + format;
  }
  wiln::store::GlobalMapOptions opt;
  if (!a.region.empty()) opt.region = wiln::store::parse_region(a.region);
  const MapDatabase db(a.db, MapDatabase::Access::ReadOnly);
  wiln::store::GlobalMapStats stats;
  const wiln::PointCloud cloud = wiln::store::load_global_map(db, a.map, opt, &stats);
  for (const auto& d : stats.dropped_descriptors)
    std::fprintf(stderr, "wiln: warning: descriptor '%s' is not in every cell; left out of the export\n", d.c_str());
  if (cloud.empty())
    throw wiln::Error("map '" + a.map + "' has no points" + (a.region.empty() ? "" : " in region " + a.region) +
                      "; nothing written");
  wiln::io::write_cloud(out, cloud);
  std::printf("exported map '%s': %s points from %s cells%s -> %s\n", a.map.c_str(), grouped(stats.points).c_str(),
              grouped(stats.cells_read).c_str(),
              opt.region ? (" (" + grouped(stats.cells_outside_region) + " cells outside the region)").c_str() : "",
              out.string().c_str());
  return 0;
}

// ——— check —————————————————————————————————————————————————————————————————————————————————————————————————

struct CheckArgs {
  std::string db;
  bool quiet = false;
};

int run_check(const CheckArgs& a) {
  const MapDatabase db(a.db, MapDatabase::Access::ReadOnly);
  const wiln::store::CheckReport r = db.check();
  if (!r.sqlite_ok) std::printf("%s: SQLite integrity check failed: %s\n", a.db.c_str(), r.sqlite_message.c_str());
  for (const auto& c : r.damaged_cells)
    std::printf("%s: damaged cell: map '%s' cell %s: %s\n", a.db.c_str(), c.map.c_str(), key_text(c.key).c_str(),
                c.problem.c_str());
  for (const auto& t : r.damaged_trajectories) std::printf("%s: damaged trajectory: %s\n", a.db.c_str(), t.c_str());
  if (r.sound()) {
    if (!a.quiet)
      std::printf("%s: sound (SQLite integrity ok; %" PRId64 " cells and %" PRId64 " trajectories decoded and verified)\n",
                  a.db.c_str(), r.cells_checked, r.trajectories_checked);
    return 0;
  }
  std::printf("%s: DAMAGED: %zu of %" PRId64 " cells, %zu of %" PRId64 " trajectories%s\n", a.db.c_str(),
              r.damaged_cells.size(), r.cells_checked, r.damaged_trajectories.size(), r.trajectories_checked,
              r.sqlite_ok ? "" : ", SQLite integrity check failed");
  return 1;
}

// ——— registration ——————————————————————————————————————————————————————————————————————————————————————————

const wiln::cli::MapRegistrar info_reg{{"info", [](CLI::App& map, int& exit_code) {
  auto a = std::make_shared<InfoArgs>();
  CLI::App* sub = map.add_subcommand("info", "List the maps of a database, or describe one map");
  sub->add_option("db", a->db, "map database file")->required();
  sub->add_option("map", a->map, "map name (omit to list every map)");
  sub->add_flag("--json", a->json, "print one JSON object");
  sub->add_flag("--config", a->config, "print the configuration the map was built with");
  sub->callback([a, &exit_code] { exit_code = run_info(*a); });
}}};

const wiln::cli::MapRegistrar export_reg{{"export", [](CLI::App& map, int& exit_code) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* sub = map.add_subcommand("export", "Write a map's stored cells (the global map) as one PLY or PCD cloud");
  sub->add_option("db", a->db, "map database file")->required();
  sub->add_option("map", a->map, "map name")->required();
  sub->add_option("--format", a->format, "ply | pcd (default: from --out, else ply)")->check(CLI::IsMember({"ply", "pcd"}));
  sub->add_option("--out", a->out, "output file .ply / .pcd (default: MAP.FORMAT here); written atomically");
  sub->add_option("--region", a->region, "keep points with xmin <= x <= xmax and ymin <= y <= ymax (map frame, m)")
      ->type_name("XMIN,YMIN,XMAX,YMAX");
  sub->callback([a, &exit_code] { exit_code = run_export(*a); });
}}};

const wiln::cli::MapRegistrar check_reg{{"check", [](CLI::App& map, int& exit_code) {
  auto a = std::make_shared<CheckArgs>();
  CLI::App* sub = map.add_subcommand(
      "check", "Verify a database: SQLite integrity, every cell and trajectory decoded (exit 0 sound, 1 damaged)");
  sub->add_option("db", a->db, "map database file")->required();
  sub->add_flag("--quiet", a->quiet, "print only problems");
  sub->callback([a, &exit_code] { exit_code = run_check(*a); });
}}};

const wiln::cli::Registrar reg{{"map", [](CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand("map", "Map database: info, export, check (docs/store.md)");
  sub->require_subcommand(1);
  auto& subs = wiln::cli::map_registry();
  std::sort(subs.begin(), subs.end(), [](const auto& x, const auto& y) { return x.name < y.name; });
  for (auto& s : subs) s.setup(*sub, exit_code);
}}};

}  // namespace
