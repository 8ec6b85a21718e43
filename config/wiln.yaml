# wiln configuration: the parameters of the field report's Table 1 with their values, section by section.
# Every key is optional (absent keys take these same defaults); an unknown or misspelt key, or a value out of
# range, is an error that names the key. Symbols in comments are the report's (§3, Table 1).

registration:                      # §3.2, Fig. 3: the ICP chain
  reading_filters:                 # applied in order to every reading, in the lidar frame
    - bounding_box:                # b_1: the robot body (removed)
        {x_min: -1.5, x_max: 0.5, y_min: -1.0, y_max: 1.0, z_min: -1.0, z_max: 0.5, remove_inside: true}
    - bounding_box:                # b_2: behind the robot (removed)
        {x_min: -10.0, x_max: -1.5, y_min: -2.5, y_max: 2.5, z_min: -1.0, z_max: 1.0, remove_inside: true}
    - random_sampling:             # η_s: share of points kept
        {ratio: 0.7, seed: 0}
    - radius:                      # r: maximum radius around the lidar (m); min_radius is wiln's addition
        {max_radius: 80.0, min_radius: 0.0}
    # - voxel_grid: {size: 0.25}   # not in Table 1; one point per voxel (m)
  reference:
    surface_normals:
      knn: 15                      # n_n (Table 1, "surface normal points filter")
      min_planarity_ratio: 1.0e-4  # below: degenerate neighbourhood (line/point), flagged, never NaN
    use_existing_normals: true     # keep normals that come with the reference (a map)
    sensor_origin: [0.0, 0.0, 0.0] # normals point toward it (reference frame) when points carry no view direction
  matcher:                         # kd-tree matcher
    knn: 7                         # n_m
    epsilon: 1.0                   # ε (approximate search, Arya & Mount; libnabo semantics)
    max_distance: 2.0              # d_max (m)
    reuse_neighbours: true         # exact neighbour reuse between iterations (docs/registration.md)
    reuse_extra: 0                 # extra cached neighbours per point; 0 = max(4, n_m)
    reuse_margin: 0.5              # search radius beyond d_max kept in the cache (m)
    reuse_max_step: 0.05           # points that moved more in the last iteration skip building the cache (m)
  outlier_filter:
    trimmed_distance:
      ratio: 0.7                   # η_d: share of the closest pairs kept
  error_minimizer:
    type: point_to_plane           # eq. 2; or point_to_point (for comparison)
    force_4dof: true               # optimize x, y, z, yaw; roll and pitch from the prior (§3.2)
  transformation_checkers:
    differential:
      min_diff_rotation: 0.001     # ε_θmin (rad)
      min_diff_translation: 0.01   # ε_tmin (m)
      smooth_length: 2             # iterations averaged (WILN's configs; libpointmatcher's default is 3)
    counter:
      max_iterations: 40           # i_max
    bound:                         # error when the estimate leaves the prior by more than this
      enabled: true
      max_rotation: 1.0            # rad
      max_translation: 5.0         # m

register:                          # `wiln register` only: a pair without the 100 Hz prior of teach and repeat
  # Coarse stages run before the chain above, which always runs last and unchanged. One stage that keeps
  # 95 % of the pairs in 6-DOF brings a pair that starts ~0.5 m off into the chain's basin; with the chain
  # alone, η_d = 0.7 stalls at a fixed point ~48 cm away on the small_gicp pair (docs/registration.md).
  coarse_stages:
    - {name: coarse, trimmed_ratio: 0.95, max_distance: 2.0, force_4dof: false, max_iterations: 40}

# Localization prior and scan deskewing (report §3.1; ALGORITHMS.md §9). Read by wiln::prior::read_prior_config;
# every key is optional (absent = the default shown), unknown keys are errors.
# Frames: world (z up, yaw 0 and origin at the start), robot (x forward, z up); extrinsics are
# T_robot_sensor as "x y z roll pitch yaw" (m, rad; R = Rz(yaw)·Ry(pitch)·Rx(roll)), p_robot = T · p_sensor.
prior:
  madgwick:
    gain: 0.1                # β of Madgwick et al. 2011 (eq. 44); imu_filter_madgwick's default. Larger:
                             # faster roll/pitch convergence (30° in ≈2.5 s at 0.1), more accelerometer noise.
    gravity: 9.80665         # m/s², the norm a resting accelerometer reads
    accel_rejection: 0.25    # skip the gravity correction when | ‖a‖/g − 1 | > this (impacts, braking)
    max_dt: 0.05             # s; a longer step between IMU samples is a gap: counted, warned, integrated
    init_samples: 20         # IMU samples whose mean specific force gives the initial roll/pitch (yaw 0)
    estimate_gyro_bias: true # when that window is stationary, its mean gyro rate is taken as the bias
    stationary_gyro: 0.02    # rad/s; stationary if the RMS of ‖ω‖ over the window is below this ...
    stationary_accel: 0.2    # m/s²; ... and the standard deviation of ‖a‖ is below this
    compensate_centripetal: true  # subtract ω × (v_wheels + ω × r_imu) from the accelerometer first: turning
                             # at 1 rad/s and 1 m/s otherwise reads as a 5.8° roll
  odometry:
    track_width: 1.0         # m, effective skid-steer track B: ω = (v_right − v_left) / B (slip makes it
                             # larger than the geometric one; diagnostic only, yaw comes from the IMU)
    scale: 1.0               # longitudinal factor s: v = s·(v_left + v_right)/2 (Warthog: ≈0.95 wheels, ≈0.63 tracks on snow)
    timeout: 0.5             # s; a wheel sample older than this is stale: the prior stops translating (warned)
  extrinsics:
    robot_to_lidar: [0, 0, 0, 0, 0, 0]  # T_robot_lidar, x y z roll pitch yaw
    robot_to_imu: [0, 0, 0, 0, 0, 0]    # T_robot_imu, x y z roll pitch yaw (only its rotation matters)
  trajectory:
    extrapolation: constant_velocity  # past the newest pose: none | hold | constant_velocity
    max_extrapolation: 0.1   # s past the newest pose that may be extrapolated; beyond is an error
    max_gap: 0.05            # s; a query inside a longer gap between poses is an error, not a straight line
    max_duration: 0          # s of history kept online; 0 keeps everything (offline)
  deskew:
    enabled: true
    reference: start         # the time every point is moved to: start (first point) | end (last point) | stamp
    time_unit: auto          # per-point time: auto | seconds | nanoseconds | absolute (relative ones are to the stamp)
    max_sweep: 1.0           # s, the longest plausible sweep (bounds the unit detection)
    grid_step: 0.0001        # s, grid on which the sweep's motion is evaluated exactly (error ≤ r·(ω·h)²/8)
