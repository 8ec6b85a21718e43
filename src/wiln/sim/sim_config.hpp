#pragma once
// Every parameter of the simulator, with the report's values as defaults (config/sim.yaml documents each
// key). read_sim_config() reads the `sim:` section strictly (unknown keys are errors, config::Section).
#include <cstdint>
#include <string>
#include <vector>

#include "wiln/core/config.hpp"
#include "wiln/core/transform.hpp"

namespace wiln::sim {

struct WorldConfig {
  double resolution = 2.0;        // height-field cell, m
  double margin = 150.0;          // terrain beyond the path network's bounding box, m (hills seen at 200 m)
  double valley_depth = 40.0;     // hills rise this much 400 m off the valley axis (§4.3, Fig. 8)
  double relief = 6.0;            // amplitude of the fractal relief, m
  double max_trail_slope = 0.15;  // trails are graded so the along-track slope stays below this (issue 5)
  double tree_density = 0.07;     // stems per m² in closed forest (boreal fir/spruce stand ≈ 700 stems/ha)
  double tree_height_min = 8.0, tree_height_max = 20.0;
  double forest_band = 60.0;      // trees only within this distance of a path or clearing (occlusion hides the rest)
  double trail_clearance = 0.8;   // trunks stay this far beyond a trail's edge
  double undergrowth_per_m = 0.5; // shrubs per metre of trail edge, each side
  double snow_depth = 0.6;        // mean settled snow depth in the open, m (late-winter Montmorency)
  double snow_under_canopy = 0.35;// fraction of open-ground depth under full canopy (interception)
  double trail_compaction = 0.5;  // snowmobile-packed trails keep this fraction of the depth (§4.3)
};

struct LidarConfig {
  // RS-32 nominal elevation angles, degrees: −25°..+15°, 0.33° spacing near the horizon (datasheet layout,
  // the same as the VLP-32C's). A unit's factory calibration differs by hundredths of a degree.
  std::vector<double> elevations_deg = {-25.0,  -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667,
                                        -4.0,   -3.667,  -3.333, -3.0,   -2.667, -2.333, -2.0,   -1.667,
                                        -1.333, -1.0,    -0.667, -0.333, 0.0,    0.333,  0.667,  1.0,
                                        1.333,  1.667,   2.333,  3.333,  4.667,  7.0,    10.333, 15.0};
  double rate_hz = 10.0;           // §4.1
  double azimuth_step_deg = 0.2;   // 1800 columns → 57 600 rays per sweep
  double max_range = 200.0;        // §4.1
  double min_range = 0.4;
  double range_noise = 0.02;       // 1σ, m (datasheet ±3 cm accuracy)
  std::string extrinsic = "0.75 0 1.15 0 0 0";  // base_link → lidar, "x y z roll pitch yaw" (front mast, §4.1)
  bool self_mask = true;           // drop returns inside the vehicle's own body box
};

struct VehicleConfig {
  double length = 2.13, width = 1.52, mass = 590.0;  // §4.1, Fig. 7
  double track_width = 1.24;       // distance between track centrelines, m (kinematic model)
  double time_constant = 0.25;     // first-order track-speed response, s
  double max_accel = 1.0;          // m/s² per track
  double max_speed = 5.0;          // 18 km/h top speed (§4.1)
  double slip_omega = 0.35;        // ICR expansion per rad/s: ω_body = ω_kin / (1 + slip_omega·|ω_kin| + snow)
  double slip_snow = 0.15;         // extra ICR expansion on loose snow
  double slip_longitudinal = 0.03; // longitudinal slip on snow (fraction of track speed)
  double slip_noise = 0.02;        // random slip variation (1σ, fraction)
  double lateral_slip = 0.05;      // sideways skid per (m/s · rad/s)
  double immobilize_depth = 0.0;   // > 0: loose snow deeper than this off-trail stops the vehicle (m)
};

struct ImuConfig {
  double rate_hz = 100.0;          // XSens MTi-10, §4.1
  // White noise per sample (1σ). Calibrated on borealtc SNOW imu_00.csv while the Husky stood still
  // (t = 14.0–17.7 s): gyro 0.0018–0.0039 rad/s, accel 0.09–0.23 m/s² (motors running). docs/sim.md §IMU.
  double gyro_noise = 0.003, accel_noise = 0.15;
  double gyro_bias_walk = 2e-5;    // rad/s per √s
  double accel_bias_walk = 5e-4;   // m/s² per √s
  double gyro_bias_init = 0.002, accel_bias_init = 0.05;  // 1σ of the turn-on bias
  // Vibration while driving on snow, per IMU axis x/y/z (1σ per sample at speed ≥ vibration_speed),
  // calibrated on borealtc SNOW imu_00.csv driving (t = 0.5–13.5 s, ≈ 0.2–0.5 m/s): first-difference σ
  // gyro 0.0246 / 0.0162 / 0.0093 rad/s, accel 1.48 / 3.19 / 0.95 m/s², minus the white noise in quadrature
  // (docs/sim.md, "Calibration"). The Husky rocks sideways (y) more than it pitches; yaw rate vibrates least.
  std::vector<double> vibration_gyro = {0.024, 0.016, 0.009};
  std::vector<double> vibration_accel = {1.5, 3.2, 0.95};
  double vibration_speed = 0.3;    // m/s at which vibration reaches full amplitude
  double gravity = 9.80665;
  std::string extrinsic = "0 0 0.4 0 0 0";  // base_link → imu
};

struct WheelConfig {
  double rate_hz = 4.0;            // 3 Hall sensors per motor → 4 Hz odometry (§4.1)
  double counts_per_metre = 60.0;  // Hall edges per metre of track (quantisation)
  double noise = 0.01;             // m/s, 1σ
  double scale_error = 0.01;       // per-side scale error (1σ, drawn once)
};

struct GnssConfig {
  bool enabled = true;
  double rate_hz = 5.0;            // Emlid Reach RS+, §4.1
  double sigma_open = 0.3;         // m, open sky (sub-metre, §5.2)
  double sigma_canopy = 6.0;       // m per unit of sky occlusion (trail occlusion ≈ 0.3–0.6: errors reach ≈ 8 m, Fig. 12)
  double satellites_open = 26, satellites_canopy = 10;
  // The antenna's phase centre in base_link (x y z, m): fixes are of this point, not of the footprint (on the
  // report's Husky, the Reach RS+ sits on the mast, §4.1). Compare fixes with `pose * antenna`.
  std::vector<double> antenna = {0.0, 0.0, 1.0};
};

struct WeatherConfig {
  std::string precipitation = "clear";  // clear | snowfall | rain | drizzle
  double intensity = 1.5;          // mm/h water equivalent
  double particle_max_range = 20.0;// precipitation returns beyond this are too weak to register
  double accumulation_per_day = 0.05;  // fresh snow per day of snowfall on open flat ground, m
  double plow_bank_per_day = 0.12; // snowbank growth along plowed garage roads, m/day (§5.3)
  double cabin_drift_per_day = 0.15;   // wind drift on the cabin's lee slope, m/day (§5.3, Fig. 16)
  // Garage-area activity that is not snowfall: plowing (the yard cleared, snowbanks at its edges, §5.3), a truck
  // parked by the garage (run R14) and the concrete blocks moved (§6.5). On by default; off gives a world
  // changed by snow alone (run R9, right after the snowfall, before the plow came).
  bool site_changes = true;
  // Snow load on conifers (§5.3 "Trails", §6.2 "deep woods"): crowns intercept the snow that does not reach
  // the ground under them, up to a capacity (load = capacity · (1 − exp(−intercepted / capacity)),
  // Hedstrom & Pomeroy 1998); loaded branches bend down about the trunk, snow lumps lie on them, and
  // shrubs are pressed down towards the snow surface.
  double crown_snow_capacity = 0.12;  // fresh snow a crown holds before it unloads, m (≈ 12 kg/m², spruce)
  double branch_droop_deg = 25.0;     // downward rotation of a full-length branch at full load, degrees
  double crown_snow_cover = 0.5;      // fraction of needle clumps carrying a visible snow lump at full load
  double shrub_flatten = 0.6;         // fraction of a shrub's height above the snow lost at full load
};

struct OperatorConfig {
  double speed = 1.25;             // m/s nominal teach speed (1–1.5 m/s)
  double lookahead = 3.0;          // m
  double curve_slowdown = 4.0;     // v = speed / (1 + curve_slowdown·|κ|)
  double min_speed = 0.5;
  double steering_noise = 0.03;    // rad/s, Ornstein–Uhlenbeck 1σ
  double max_omega = 1.0;          // rad/s (§4.2, ω_m)
  // s at rest before driving off: a person starts the recording, then drives; the IMU's attitude and gyro
  // bias initialise while the robot stands still (a prior initialised while accelerating at 0.9 m/s² starts
  // with a 5° pitch error).
  double start_delay = 2.0;
};

// People and cars moving during a run (movers.hpp), for judging the dynamic-point filter in closed loop.
struct MoversConfig {
  int count = 0;                   // 0 = none (default): the world is static during a run
  double car_fraction = 0.3;       // share of cars (on path C's road); the rest are people on any path
  double person_speed = 1.3;       // m/s, mean walking pace (±25 % per person)
  double car_speed = 4.0;          // m/s, mean (±25 %): a slow forest road
  double window = 60.0;            // m of path each mover goes back and forth over
};

struct SimConfig {
  WorldConfig world;
  LidarConfig lidar;
  VehicleConfig vehicle;
  ImuConfig imu;
  WheelConfig wheels;
  GnssConfig gnss;
  WeatherConfig weather;
  OperatorConfig op;
  MoversConfig movers;
  double physics_dt = 0.01;        // s; the IMU rate divides it
  bool real_time = false;          // pace step() to the wall clock
};

// Reads a `sim:` section (an absent or null node gives every default). Throws ConfigError.
SimConfig read_sim_config(config::Section section);
// Writes the effective configuration as YAML (for a run's manifest).
std::string to_yaml(const SimConfig& c);

}  // namespace wiln::sim
