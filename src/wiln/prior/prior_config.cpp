#include "wiln/prior/prior_config.hpp"

#include <cmath>

namespace wiln::prior {

namespace {
Isometry3 read_xyz_rpy(config::Section& s, const std::string& key) {
  const std::vector<double> v = s.numbers(key, {0, 0, 0, 0, 0, 0}, 6);
  return from_xyz_rpy(v[0], v[1], v[2], v[3], v[4], v[5]);
}
}  // namespace

PriorConfig read_prior_config(config::Section s) {
  PriorConfig c;
  c.integrator.max_time_jump = s.number("max_time_jump", c.integrator.max_time_jump, 0.01, 3600.0);
  {
    auto m = s.child("madgwick");
    auto& o = c.integrator.madgwick;
    o.gain = m.number("gain", o.gain, 0.0, 10.0);
    o.gravity = m.number("gravity", o.gravity, 9.7, 9.9);
    o.accel_rejection = m.number("accel_rejection", o.accel_rejection, 0.0, 10.0);
    o.max_dt = m.number("max_dt", o.max_dt, 1e-4, 10.0);
    o.init_samples = m.integer("init_samples", o.init_samples, 1, 10000);
    o.estimate_gyro_bias = m.flag("estimate_gyro_bias", o.estimate_gyro_bias);
    o.stationary_gyro = m.number("stationary_gyro", o.stationary_gyro, 0.0, 1.0);
    o.max_gyro_bias = m.number("max_gyro_bias", o.max_gyro_bias, 0.0, 1.0);
    o.stationary_accel = m.number("stationary_accel", o.stationary_accel, 0.0, 10.0);
    c.integrator.compensate_centripetal = m.flag("compensate_centripetal", c.integrator.compensate_centripetal);
    c.integrator.compensate_linear_acceleration =
        m.flag("compensate_linear_acceleration", c.integrator.compensate_linear_acceleration);
    m.finish();
  }
  {
    auto w = s.child("odometry");
    auto& o = c.integrator.odometry;
    o.track_width = w.number("track_width", o.track_width, 0.05, 20.0);
    o.scale = w.number("scale", o.scale, 0.01, 10.0);
    c.integrator.wheel_timeout = w.number("timeout", c.integrator.wheel_timeout, 0.0, 60.0);
    w.finish();
  }
  {
    auto e = s.child("extrinsics");
    c.robot_to_lidar = read_xyz_rpy(e, "robot_to_lidar");
    c.integrator.robot_to_imu = read_xyz_rpy(e, "robot_to_imu");
    e.finish();
  }
  {
    auto t = s.child("trajectory");
    auto& o = c.integrator.trajectory;
    const std::string ex = t.text("extrapolation", "constant_velocity", {"none", "hold", "constant_velocity"});
    o.extrapolation = ex == "none" ? Extrapolation::None : ex == "hold" ? Extrapolation::Hold : Extrapolation::ConstantVelocity;
    o.max_extrapolation = t.number("max_extrapolation", o.max_extrapolation, 0.0, 10.0);
    o.max_gap = t.number("max_gap", o.max_gap, 1e-4, 10.0);
    o.max_duration = t.number("max_duration", o.max_duration, 0.0, 1e6);
    t.finish();
  }
  {
    auto d = s.child("deskew");
    auto& o = c.deskew;
    o.enabled = d.flag("enabled", o.enabled);
    o.reference = deskew_reference_from_string(d.text("reference", "start", {"start", "end", "stamp"}));
    o.times.unit = time_unit_from_string(d.text("time_unit", "auto", {"auto", "seconds", "nanoseconds", "absolute"}));
    o.times.max_sweep = d.number("max_sweep", o.times.max_sweep, 1e-3, 10.0);
    o.grid_step = d.number("grid_step", o.grid_step, 1e-6, 1e-2);
    d.finish();
  }
  s.finish();
  return c;
}

PriorConfig load_prior_config(const std::string& path) {
  // The whole file is checked for unknown top-level sections; this module reads its own.
  return read_prior_config(config::Document::load(path).section("prior"));
}

}  // namespace wiln::prior
