#include "wiln/sim/sim_config.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "wiln/core/error.hpp"

namespace wiln::sim {
namespace {

// One field list per section drives both reading and writing, so the two cannot drift apart.
template <class V>
void visit(WorldConfig& c, V& v) {
  v.num("resolution", c.resolution, 0.25, 10);
  v.num("margin", c.margin, 0, 1000);
  v.num("valley_depth", c.valley_depth, 0, 300);
  v.num("relief", c.relief, 0, 50);
  v.num("max_trail_slope", c.max_trail_slope, 0.01, 1);
  v.num("tree_density", c.tree_density, 0, 1);
  v.num("tree_height_min", c.tree_height_min, 1, 60);
  v.num("tree_height_max", c.tree_height_max, 1, 60);
  v.num("forest_band", c.forest_band, 0, 500);
  v.num("trail_clearance", c.trail_clearance, 0, 20);
  v.num("undergrowth_per_m", c.undergrowth_per_m, 0, 10);
  v.num("snow_depth", c.snow_depth, 0, 5);
  v.num("snow_under_canopy", c.snow_under_canopy, 0, 1);
  v.num("trail_compaction", c.trail_compaction, 0, 1);
}
template <class V>
void visit(LidarConfig& c, V& v) {
  v.list("elevations_deg", c.elevations_deg);
  v.num("rate_hz", c.rate_hz, 1, 50);
  v.num("azimuth_step_deg", c.azimuth_step_deg, 0.05, 10);
  v.num("max_range", c.max_range, 1, 1000);
  v.num("min_range", c.min_range, 0, 10);
  v.num("range_noise", c.range_noise, 0, 1);
  v.str("extrinsic", c.extrinsic);
  v.flag("self_mask", c.self_mask);
}
template <class V>
void visit(VehicleConfig& c, V& v) {
  v.num("length", c.length, 0.2, 20);
  v.num("width", c.width, 0.2, 10);
  v.num("mass", c.mass, 1, 1e5);
  v.num("track_width", c.track_width, 0.1, 10);
  v.num("time_constant", c.time_constant, 0.0, 10);
  v.num("max_accel", c.max_accel, 0.01, 50);
  v.num("max_speed", c.max_speed, 0.1, 50);
  v.num("slip_omega", c.slip_omega, 0, 10);
  v.num("slip_snow", c.slip_snow, 0, 10);
  v.num("slip_longitudinal", c.slip_longitudinal, 0, 0.9);
  v.num("slip_noise", c.slip_noise, 0, 0.5);
  v.num("lateral_slip", c.lateral_slip, 0, 1);
  v.num("immobilize_depth", c.immobilize_depth, 0, 5);
}
template <class V>
void visit(ImuConfig& c, V& v) {
  v.num("rate_hz", c.rate_hz, 1, 2000);
  v.num("gyro_noise", c.gyro_noise, 0, 1);
  v.num("accel_noise", c.accel_noise, 0, 10);
  v.num("gyro_bias_walk", c.gyro_bias_walk, 0, 1);
  v.num("accel_bias_walk", c.accel_bias_walk, 0, 1);
  v.num("gyro_bias_init", c.gyro_bias_init, 0, 1);
  v.num("accel_bias_init", c.accel_bias_init, 0, 5);
  v.list("vibration_gyro", c.vibration_gyro);
  v.list("vibration_accel", c.vibration_accel);
  v.num("vibration_speed", c.vibration_speed, 0.01, 20);
  v.num("gravity", c.gravity, 0, 20);
  v.str("extrinsic", c.extrinsic);
}
template <class V>
void visit(WheelConfig& c, V& v) {
  v.num("rate_hz", c.rate_hz, 0.5, 1000);
  v.num("counts_per_metre", c.counts_per_metre, 0, 1e6);
  v.num("noise", c.noise, 0, 1);
  v.num("scale_error", c.scale_error, 0, 0.5);
}
template <class V>
void visit(GnssConfig& c, V& v) {
  v.flag("enabled", c.enabled);
  v.num("rate_hz", c.rate_hz, 0.1, 100);
  v.num("sigma_open", c.sigma_open, 0, 100);
  v.num("sigma_canopy", c.sigma_canopy, 0, 100);
  v.num("satellites_open", c.satellites_open, 0, 100);
  v.num("satellites_canopy", c.satellites_canopy, 0, 100);
  v.list("antenna", c.antenna);
}
template <class V>
void visit(WeatherConfig& c, V& v) {
  v.str("precipitation", c.precipitation, {"clear", "snowfall", "rain", "drizzle"});
  v.num("intensity", c.intensity, 0, 100);
  v.num("particle_max_range", c.particle_max_range, 0, 200);
  v.num("accumulation_per_day", c.accumulation_per_day, 0, 2);
  v.num("plow_bank_per_day", c.plow_bank_per_day, 0, 2);
  v.num("cabin_drift_per_day", c.cabin_drift_per_day, 0, 2);
  v.flag("site_changes", c.site_changes);
  v.num("crown_snow_capacity", c.crown_snow_capacity, 0.001, 5);
  v.num("branch_droop_deg", c.branch_droop_deg, 0, 80);
  v.num("crown_snow_cover", c.crown_snow_cover, 0, 1);
  v.num("shrub_flatten", c.shrub_flatten, 0, 1);
}
template <class V>
void visit(OperatorConfig& c, V& v) {
  v.num("speed", c.speed, 0.05, 10);
  v.num("lookahead", c.lookahead, 0.2, 50);
  v.num("curve_slowdown", c.curve_slowdown, 0, 100);
  v.num("min_speed", c.min_speed, 0.01, 10);
  v.num("steering_noise", c.steering_noise, 0, 2);
  v.num("max_omega", c.max_omega, 0.05, 10);
  v.num("start_delay", c.start_delay, 0, 3600);
}

template <class V>
void visit(MoversConfig& c, V& v) {
  double n = c.count;
  v.num("count", n, 0, 1000);
  c.count = static_cast<int>(n);
  v.num("car_fraction", c.car_fraction, 0, 1);
  v.num("person_speed", c.person_speed, 0, 10);
  v.num("car_speed", c.car_speed, 0, 40);
  v.num("window", c.window, 1, 5000);
}

struct Reader {
  config::Section& s;
  void num(const char* k, double& x, double lo, double hi) { x = s.number(k, x, lo, hi); }
  void flag(const char* k, bool& x) { x = s.flag(k, x); }
  void str(const char* k, std::string& x, const std::vector<std::string>& allowed = {}) { x = s.text(k, x, allowed); }
  void list(const char* k, std::vector<double>& x) { x = s.numbers(k, x); }
};

struct Writer {
  std::ostringstream& o;
  void num(const char* k, double& x, double, double) { o << "    " << k << ": " << x << "\n"; }
  void flag(const char* k, bool& x) { o << "    " << k << ": " << (x ? "true" : "false") << "\n"; }
  void str(const char* k, std::string& x, const std::vector<std::string>& = {}) {
    o << "    " << k << ": \"" << x << "\"\n";
  }
  void list(const char* k, std::vector<double>& x) {
    o << "    " << k << ": [";
    for (size_t i = 0; i < x.size(); ++i) o << (i ? ", " : "") << x[i];
    o << "]\n";
  }
};

template <class T>
void read_child(config::Section& parent, const char* key, T& c) {
  config::Section s = parent.child(key);
  Reader r{s};
  visit(c, r);
  s.finish();
}

template <class T>
void write_child(std::ostringstream& o, const char* key, T c) {
  o << "  " << key << ":\n";
  Writer w{o};
  visit(c, w);
}

}  // namespace

SimConfig read_sim_config(config::Section s) {
  SimConfig c;
  read_child(s, "world", c.world);
  read_child(s, "lidar", c.lidar);
  read_child(s, "vehicle", c.vehicle);
  read_child(s, "imu", c.imu);
  read_child(s, "wheels", c.wheels);
  read_child(s, "gnss", c.gnss);
  read_child(s, "weather", c.weather);
  read_child(s, "operator", c.op);
  read_child(s, "movers", c.movers);
  c.physics_dt = s.number("physics_dt", c.physics_dt, 1e-4, 0.1);
  c.real_time = s.flag("real_time", c.real_time);
  s.finish();
  if (c.lidar.elevations_deg.empty() || c.lidar.elevations_deg.size() > 128)
    throw ConfigError("config: '" + s.path() + ".lidar.elevations_deg' must hold 1 to 128 angles");
  if (c.world.tree_height_max < c.world.tree_height_min)
    throw ConfigError("config: '" + s.path() + ".world.tree_height_max' is below tree_height_min");
  for (const auto* v : {&c.imu.vibration_gyro, &c.imu.vibration_accel}) {
    bool ok = v->size() == 3;
    for (double x : *v) ok = ok && x >= 0 && x <= 50;
    if (!ok) throw ConfigError("config: '" + s.path() + ".imu.vibration_gyro' and 'vibration_accel' must be three values (x y z) in [0, 50]");
  }
  {
    bool ok = c.gnss.antenna.size() == 3;
    for (double x : c.gnss.antenna) ok = ok && std::isfinite(x) && std::abs(x) <= 10;
    if (!ok) throw ConfigError("config: '" + s.path() + ".gnss.antenna' must be three values (x y z in base_link, m) within ±10 m");
  }
  parse_xyz_rpy(c.lidar.extrinsic);  // validates (throws wiln::Error)
  parse_xyz_rpy(c.imu.extrinsic);
  return c;
}

std::string to_yaml(const SimConfig& c) {
  std::ostringstream o;
  o << std::setprecision(17) << "sim:\n";  // every double as written (a world is regenerated from these values)
  write_child(o, "world", c.world);
  write_child(o, "lidar", c.lidar);
  write_child(o, "vehicle", c.vehicle);
  write_child(o, "imu", c.imu);
  write_child(o, "wheels", c.wheels);
  write_child(o, "gnss", c.gnss);
  write_child(o, "weather", c.weather);
  write_child(o, "operator", c.op);
  write_child(o, "movers", c.movers);
  o << "  physics_dt: " << c.physics_dt << "\n  real_time: " << (c.real_time ? "true" : "false") << "\n";
  return o.str();
}

}  // namespace wiln::sim
