# wiln simulator defaults (docs/sim.md). Every key is optional; an unknown key is an error.
# Read by `wiln sim world|drive --config FILE` from the `sim:` section.
sim:
  world:
    resolution: 2.0          # height-field cell, m
    margin: 150.0            # terrain beyond the path network's bounding box, m
    valley_depth: 40.0       # the hills rise this much 400 m off the valley floor (report §4.3, Fig. 8)
    relief: 6.0              # fractal relief amplitude, m
    max_trail_slope: 0.15    # trails graded to at most this slope (issue 5: ≈ 15 %)
    tree_density: 0.07       # conifer stems per m² in closed forest
    tree_height_min: 8.0     # m
    tree_height_max: 20.0    # m
    forest_band: 60.0        # trees only within this distance of a path (occlusion hides the rest)
    trail_clearance: 0.8     # trunks stay this far outside a trail's edge, m
    undergrowth_per_m: 0.5   # shrubs per metre of trail edge, each side
    snow_depth: 0.6          # settled snow depth in the open, m
    snow_under_canopy: 0.35  # fraction of the open depth under full canopy
    trail_compaction: 0.5    # packed trails keep this fraction of the depth (§4.3: snowmobile-compacted)
  lidar:                     # Robosense RS-32 (§4.1)
    # elevations_deg: [...]  # 32 nominal angles −25°..+15°, 0.33° near the horizon (see sim_config.hpp)
    rate_hz: 10.0
    azimuth_step_deg: 0.2    # 1800 columns → 57 600 rays per sweep
    max_range: 200.0
    min_range: 0.4
    range_noise: 0.02        # 1σ, m
    extrinsic: "0.75 0 1.15 0 0 0"   # base_link → lidar: x y z roll pitch yaw (m, rad); front mast
    self_mask: true          # rays blocked by the vehicle body return nothing
  vehicle:                   # Clearpath Warthog on tracks (§4.1)
    length: 2.13
    width: 1.52
    mass: 590.0
    track_width: 1.24        # kinematic track separation, m
    time_constant: 0.25      # first-order track-speed response, s
    max_accel: 1.0           # m/s²
    max_speed: 5.0           # 18 km/h
    slip_omega: 0.35         # ICR expansion per rad/s of kinematic yaw rate
    slip_snow: 0.15          # extra ICR expansion on loose snow
    slip_longitudinal: 0.03  # longitudinal slip on loose snow
    slip_noise: 0.02         # slow random slip variation, 1σ
    lateral_slip: 0.05       # sideways skid per (m/s · rad/s)
    immobilize_depth: 0.0    # > 0: loose snow deeper than this off the trail immobilizes the vehicle, m
  imu:                       # XSens MTi-10 (§4.1); magnitudes from borealtc SNOW (docs/sim.md)
    rate_hz: 100.0
    gyro_noise: 0.003        # rad/s per sample, 1σ
    accel_noise: 0.15        # m/s² per sample, 1σ
    gyro_bias_walk: 2.0e-5   # rad/s/√s
    accel_bias_walk: 5.0e-4  # m/s²/√s
    gyro_bias_init: 0.002    # rad/s, 1σ
    accel_bias_init: 0.05    # m/s², 1σ
    vibration_gyro: [0.024, 0.016, 0.009]  # rad/s per IMU axis x y z, 1σ at full vibration (borealtc SNOW 00)
    vibration_accel: [1.5, 3.2, 0.95]      # m/s² per axis x y z (borealtc SNOW 00 driving)
    vibration_speed: 0.3     # m/s at which vibration is full
    gravity: 9.80665
    extrinsic: "0 0 0.4 0 0 0"       # base_link → imu
  wheels:                    # Hall-effect encoders (§4.1)
    rate_hz: 4.0
    counts_per_metre: 60.0
    noise: 0.01              # m/s, 1σ
    scale_error: 0.01        # per-side scale error, 1σ
  gnss:                      # Emlid Reach RS+ (§4.1, §5.2)
    enabled: true
    rate_hz: 5.0
    sigma_open: 0.3          # m
    sigma_canopy: 6.0        # m per unit of sky occlusion (Fig. 12: errors up to ≈ 8 m on trails)
    satellites_open: 26
    satellites_canopy: 10
    antenna: [0.0, 0.0, 1.0]   # phase centre in base_link (x y z, m): gnss.csv holds fixes of this point
  weather:
    precipitation: clear     # clear | snowfall | rain | drizzle
    intensity: 1.5           # mm/h
    particle_max_range: 20.0 # m
    accumulation_per_day: 0.05  # fresh snow on open flat ground, m/day
    plow_bank_per_day: 0.12     # snowbank growth along plowed garage roads, m/day
    cabin_drift_per_day: 0.15   # wind drift by the cabin, m/day
    site_changes: true          # plowing (banks), a truck by the garage (R14), moved concrete blocks (§6.5); false: snow only (R9)
    # Snow load on conifers and shrubs (§5.3 Trails, §6.2 deep woods). The crowns intercept what the ground
    # under them does not get; load = capacity·(1 − exp(−intercepted/capacity)) (Hedstrom & Pomeroy 1998).
    crown_snow_capacity: 0.12   # fresh snow a crown holds before unloading, m (≈ 12 kg/m² for spruce)
    branch_droop_deg: 25.0      # downward rotation of a full-length branch at full load, degrees
    crown_snow_cover: 0.5       # fraction of needle clumps carrying a visible snow lump at full load
    shrub_flatten: 0.6          # fraction of a shrub's height above the snow surface lost at full load
  operator:                  # scripted teach driver
    speed: 1.25              # m/s
    lookahead: 3.0           # m
    curve_slowdown: 4.0      # v = speed / (1 + k·|κ|)
    min_speed: 0.5
    steering_noise: 0.03     # rad/s
    max_omega: 1.0           # rad/s (§4.2)
    start_delay: 2.0         # s at rest before driving off (the IMU initialises standing still)
  movers:                    # people and cars moving during a run (off by default), to judge a dynamic-point filter
    count: 0                 # number of movers, drawn from the world seed
    car_fraction: 0.3        # share of cars (on path C); the rest are people walking on any path
    person_speed: 1.3        # m/s mean (±25 %)
    car_speed: 4.0           # m/s mean (±25 %)
    window: 60.0             # m of path each mover goes back and forth over
  physics_dt: 0.01           # s (must divide the IMU period)
  real_time: false           # pace to the wall clock
