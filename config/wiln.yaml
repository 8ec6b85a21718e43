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
      knn: 15                      # n_n (Table 1, "surface normal points filter"); = mapping.surface_normals (checked)
      min_planarity_ratio: 1.0e-4  # below: degenerate neighbourhood (line/point), flagged, never NaN
    use_existing_normals: true     # keep normals that come with the reference (`wiln register`; a teach or repeat map
                                   # always keeps its own, maintained by the mapper)
    sensor_origin: [0.0, 0.0, 0.0] # normals point toward it (reference frame) when points carry no view direction
  matcher:                         # kd-tree matcher
    knn: 7                         # n_m
    epsilon: 1.0                   # ε (approximate search, Arya & Mount; libnabo semantics)
    max_distance: 2.0              # d_max (m)
    reuse_neighbours: true         # neighbour reuse between iterations, same ε guarantee as a fresh search (docs/registration.md)
    reuse_extra: 0                 # extra cached neighbours per point; 0 = automatic: none when epsilon > 0, max(4, n_m) when 0
    reuse_anchor_epsilon: 0.0      # ε of the searches that fill the cache (≤ epsilon); 0 = exact (most reuse)
    reuse_margin: 0.5              # search radius beyond d_max kept in the cache (m)
    reuse_max_step: 0.05           # points that moved more in the last iteration skip building the cache (m)
  outlier_filter:
    trimmed_distance:
      ratio: 0.7                   # η_d: share of the closest pairs kept
  error_minimizer:
    type: point_to_plane           # eq. 2; or point_to_point (for comparison)
    force_4dof: false              # true: optimize x, y, z, yaw only, roll and pitch from the prior, as §3.2 does
                                   # ("assuming that the prior roll and pitch angles are already optimal"). With
                                   # wiln's Madgwick prior (0.4° median tilt error) that drifts 1.2 % vertically in
                                   # the simulated forest and layers the map; 6-DOF: 0.1 % (docs/teach_repeat.md)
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
  overlap_distance: 0.5            # m: the scan overlap diagnostic counts reading points with a map point this close
                                   # at the solution (the report's §5.3 measure, Fig. 15)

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
  max_time_jump: 1.0         # s; an IMU or wheel sample stamped this much after the previous one is held until the
                             # next shows a real gap (it continues from it) or a wrong stamp (dropped, warned)
  madgwick:
    gain: 0.02               # β of Madgwick et al. 2011 (eq. 44). imu_filter_madgwick's default is 0.1: faster
                             # roll/pitch convergence (30° in ≈2.5 s), but a tracked robot's vibration passes
                             # through. In the simulated forest (BorealTC-calibrated vibration) the tilt error is
                             # 0.42° median / 1.09° p95 at 0.02 against 1.05° / 1.95° at 0.1, and 4-DOF
                             # registration (roll, pitch from this prior) builds that tilt into the map.
    gravity: 9.80665         # m/s², the norm a resting accelerometer reads
    accel_rejection: 0.25    # skip the gravity correction when | ‖a‖/g − 1 | > this (impacts, braking)
    max_dt: 0.05             # s; a longer step between IMU samples is a gap: counted, warned, integrated
    init_samples: 20         # IMU samples whose mean specific force gives the initial roll/pitch (yaw 0)
    estimate_gyro_bias: true # when that window is stationary, its mean gyro rate is taken as the bias
    stationary_gyro: 0.02    # rad/s; stationary if the RMS spread of ω about its mean over the window is below this,
    max_gyro_bias: 0.05      # rad/s; ... its mean rate (taken as the bias) below this (more is a turn), and the
                             # wheels (when there are any) saw no motion ...
    stationary_accel: 0.2    # m/s²; ... and the standard deviation of ‖a‖ is below this
    compensate_centripetal: true  # subtract ω × (v_wheels + ω × r_imu) from the accelerometer first: turning
                             # at 1 rad/s and 1 m/s otherwise reads as a 5.8° roll
    compensate_linear_acceleration: true  # and the wheels' dv/dt: accelerating at 0.5 m/s² reads as a 2.9° pitch,
                             # which 4-DOF registration would build into the map
  odometry:
    track_width: 1.0         # m, effective skid-steer track B: ω = (v_right − v_left) / B (slip makes it
                             # larger than the geometric one; diagnostic only, yaw comes from the IMU)
    scale: 1.0               # longitudinal factor s: v = s·(v_left + v_right)/2, and s·v of a body-velocity twist
                             # (nav_msgs/Odometry) (Warthog: ≈0.95 wheels, ≈0.63 tracks on snow)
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

mapping:                           # §3.3–3.4: the map 𝒢𝒬 (docs/mapping.md). Read by mapping::read_mapping_config.
  min_distance_new_point: 0.1      # ρ (m, Table 1): a registered point joins the map only if no map point is closer
  cell_size: 20.0                  # v_s (m, Table 1): voxel-manager cell edge
  sensor_range: 80.0               # r (m): the same r as registration's radius filter (checked equal); the dynamic
                                   # filter and the voxel manager's window use it too
  buffer_cells: 2                  # cells kept on each side of the sensor range (§3.3, Fig. 4)
  rewindow_cells: 2                # a window bound follows the sensor once it moved this many cells (hysteresis)
  background_update: true          # teach: a sweep's map update runs while the next sweep registers (false: before
                                   # the sweep's pose is returned; docs/mapping.md "Map updates off the pose path")
  surface_normals:                 # post filter 1 (ALGORITHMS.md §2)
    knn: 15                        # n_n (Table 1), the point itself included
    min_planarity_ratio: 1.0e-4    # middle/largest eigenvalue below this: degenerate (flagged, never NaN)
    max_distance: 1.0              # m; farther points are not neighbours (bounds the incremental update)
    recompute_delay: 0             # map updates an old point's normal may lag a change of its neighbourhood (new
                                   # points: at once). 8: map update 0.75x, but ~1.5x the static points removed
                                   # (docs/mapping.md "Incremental normals")
  dynamic_filter:                  # post filter 2 (ALGORITHMS.md §4; Pomerleau et al. 2014)
    enabled: true
    tau_d: 0.8                     # τ_d (Table 1): points more likely dynamic than this are removed
    prior: 0.6                     # probability of being dynamic given to a new point (norlab_icp_mapper)
    alpha: 0.8                     # P(static → static)
    beta: 0.99                     # P(dynamic → dynamic)
    beam_half_angle: 0.01          # β_h (rad): a map point is updated by the nearest beam within 2·β_h
    eps_a: 0.01                    # ε_A: range-proportional sensor error
    eps_d: 0.01                    # ε_D (m): fixed sensor error
    surface_aware: true            # compare beams with the map point's surface, not the point (docs/mapping.md);
                                   # false: ALGORITHMS.md §4 as written (erodes ground between lidar rings)
  update_condition:                # when a registered scan enters the map (norlab_icp_mapper's updateCondition)
    type: every_scan               # every_scan (teach default) | distance (m) | delay (s) | overlap (ratio)
    # value: 1.0                   # threshold for distance / delay / overlap (update when the scan overlap, §5.3, < value)
  reference:                       # the ICP reference snapshot (docs/mapping.md)
    radius: 100.0                  # m around the sensor (0 = whole local map); ≥ sensor_range + d_max + drift
    rebuild_distance: 10.0         # m the sensor may move before a cropped snapshot is rebuilt
    rebuild_every: 8               # teach: sweeps between snapshot requests while the map changes (docs/mapping.md; 1 = every sweep)
    background: true               # build snapshots off the hot path (false: inside update())
  # input_filters:                 # robot-body removal before insertion; absent: registration's bounding boxes
  #   - bounding_box: {x_min: -1.5, x_max: 0.5, y_min: -1.0, y_max: 1.0, z_min: -1.0, z_max: 0.5, remove_inside: true}

store:                             # map database (report §3.3–3.4; docs/store.md): one SQLite file, WAL mode
  compression_level: 1             # zlib level of the cell blobs, 0 (none) … 9; level 6 is 2.2× slower on real
                                   # lidar cells for a 1.6 % smaller file (docs/store.md)
  synchronous: full                # full: every commit fsyncs the write-ahead log (survives power loss);
                                   # normal: survives a killed process, may lose the last commits on power loss
  busy_timeout: 10.0               # s a connection waits for another connection's write lock before failing

# Path following (report §3.5, eqs. 3–4, Table 1; ALGORITHMS.md §8). Read by wiln::control::read_controller_config;
# every key is optional (absent = the default shown), unknown keys are errors.
path_following:
  k: 0.4                     # regulator path convergence: φ_c = atan(−k·x_n·exp(−k·x_t)) (eq. 3)
  K_h: 3.0                   # compensation angular speed command: ω = K_h·(φ_c + θ_e) (eq. 4)
  omega_max: 1.0             # ω_m, rad/s: |ω| ≤ ω_m
  K_g: 0.5                   # goal position factor, m: v = v_nom·exp(−K_g/d_g) (eq. 4)
  v_nom: 1.5                 # linear nominal speed, m/s
  v_min: 0.5                 # linear minimal speed, m/s (v is clamped to [v_min, v_max]; must be ≤ v_max)
  v_max: 1.5                 # linear maximal speed, m/s
  tau_g: 0.15                # goal tolerance τ_g, m: the repeat ends within τ_g of the path's last pose
  tau_w: 1.0                 # waypoint (safety) tolerance τ_w, m: stop when the closest reference pose is farther
  curvature_speed: false     # GeRoNa's curvature slowdown; off as in the report (teach noise made it jerky, §3.5)
  curvature_gain: 1.0        # m; v = v_nom·exp(−(K_g/d_g + gain·mean|κ| ahead)) when curvature_speed is on
  curvature_lookahead: 2.0   # m of path ahead over which that mean |κ| is taken
  window_forward: 3.0        # m: the projection is searched this far ahead of the previous one (ICP jumps ≤ 0.5 m, §6.1)
  window_backward: 1.0       # m: ... and this far behind it (so a loop's start or a return leg is never taken)
  init_slack: 0.5            # m: at start, the earliest part of the path within this of the closest one is joined
  turn_in_place: true        # rotate on the spot (v = 0) at a segment start misaligned by more than ...
  turn_in_place_enter: 0.5   # rad (the recorder's in-place turn threshold)
  turn_in_place_exit: 0.1    # rad: ... until the heading error is below this
  heading_from: pose         # path heading θ_t: pose (taught orientation) | positions (chords, for drawn paths)
  curvature_neighbours: 10   # κ per pose from this many neighbours along the path (report §5.4)

# Reference path recording in the teach phase (report §3.4, Table 1; ALGORITHMS.md §7). Read by
# wiln::control::read_recorder_config (or read_recorder_keys by a module sharing this section).
teach:
  d_ref: 0.05                    # m, reference trajectory pose distance: a pose is kept ≥ d_ref (3-D) from the last
  direction_flip_distance: 0.25  # m of sustained motion against the driving direction before it flips (new segment);
                                 # ICP noise of a few cm never adds up to it
  direction_flip_poses: 3        # ... in this many consecutive poses: one localization jump backwards is not a reversal
  turn_yaw: 0.5                  # rad: a yaw change this large ...
  turn_max_translation: 0.3      # m: ... within this translation is an in-place turn (new segment)
  smoothing_half_window: 0       # w: moving average of positions over 2w+1 poses; 0 = poses as taught (the report)
  localization:                  # checks a teach registration must pass before it enters the map
    min_overlap: 0.35            # scan overlap (registration.overlap_distance, §5.3) below this: not entered in the map
    min_reading_points: 200      # fewer reading points after the filters: too few to constrain the pose
    max_jump_translation: 0.5    # m between the prior and ICP in one sweep: larger is a wrong minimum, not motion
    max_jump_rotation: 0.1       # rad
    drift_per_metre: 0.05        # ... plus this × the metres the prior integrated since the last accepted registration
    blind_speed: 2.0             # m/s: ... plus this × the seconds the prior could not see translation (wheels stale, IMU gap)
    blind_yaw_rate: 1.0          # rad/s: rotation bound + this × the seconds of IMU gaps (a stall must not refuse every sweep after it)
    max_widening_translation: 2.0  # m: at most this much wider (ICP's basin: beyond it an operator gives the pose)
    max_widening_rotation: 0.5     # rad

# Repeat phase (report §3.4–3.5; issue 6): starting from the operator-given pose, and localization failures.
repeat:
  init_sweeps: 3                 # consecutive accepted registrations needed to start from the given pose
  init_attempts: 20              # sweeps to reach that; otherwise the start is refused (report §5.3, Fig. 18)
  recover_sweeps: 3              # after a failure stopped the robot: accepted sweeps in a row to resume ...
  recover_timeout: 3.0           # s ... within this; otherwise an operator must intervene
  localization:
    min_overlap: 0.35            # a lower scan overlap (§5.3) stops the robot (snow accumulation, map change)
    min_reading_points: 200      # fewer reading points after the filters (a blocked lidar) stops it too
    max_jump_translation: 0.5    # m between prior and ICP in one sweep
    max_jump_rotation: 0.1       # rad
    drift_per_metre: 0.05        # ... plus this × the metres the prior integrated since the last accepted registration
    blind_speed: 2.0             # m/s: ... plus this × the seconds the prior could not see translation (wheels stale, IMU gap)
    blind_yaw_rate: 1.0          # rad/s: rotation bound + this × the seconds of IMU gaps
    max_widening_translation: 2.0  # m: at most this much wider
    max_widening_rotation: 0.5     # rad
