#pragma once
// The `mapping` configuration section (report §3.3, Table 1 "Mapping"; ALGORITHMS.md §2–5). Every key has the
// Table 1 value (or norlab_icp_mapper's, where Table 1 is silent) as its default; config/wiln.yaml lists
// them all with a comment each. Unknown keys and out-of-range values are ConfigErrors naming the key.
#include <string>

#include "wiln/core/config.hpp"
#include "wiln/registration/icp.hpp"
#include "wiln/registration/reading_filters.hpp"

namespace wiln::mapping {

// When a registered scan is merged into the map (norlab_icp_mapper's `updateCondition`).
enum class UpdateCondition {
  EveryScan,  // every scan (the teach default)
  Distance,   // travelled more than `value` m since the last map update
  Delay,      // more than `value` s (scan stamps) since the last map update
  Overlap,    // the registration's overlap fell below `value` (in [0, 1])
};
const char* to_string(UpdateCondition c);

// Surface normal post filter (report §3.3 post filter 1; ALGORITHMS.md §2).
struct NormalOptions {
  int knn = 15;                      // n_n: neighbours (the point itself included)
  double min_planarity_ratio = 1e-4; // middle/largest eigenvalue below this: degenerate (flagged, never NaN)
  // Neighbours farther than this are not part of a point's neighbourhood (a point with fewer than 3 within it
  // is degenerate). Bounds the work of the incremental update: see docs/mapping.md.
  double max_distance = 1.0;         // m
  // An old point whose neighbourhood changed gets its new normal at most this many map updates later (new points
  // get theirs at once): a point dirtied again meanwhile is recomputed once, not each time (far, sparse crowns
  // churn: 2.4× fewer normals at 8, the map update 0.75× as long). 0 (default): every update. Measured price of 8:
  // the dynamic filter, seeing older normals, removes ≈ 1.5× as many points of a static scene (docs/mapping.md).
  // flush() completes every pending normal.
  int recompute_delay = 0;           // map updates
};

// Dynamic-point filter (report §3.3 post filter 2; ALGORITHMS.md §4; Pomerleau et al. 2014).
struct DynamicFilterOptions {
  bool enabled = true;
  double threshold = 0.8;        // τ_d: points with a probability of being dynamic above it are removed
  double prior = 0.6;            // probability given to a new map point
  double alpha = 0.8;            // P(static → static)
  double beta = 0.99;            // P(dynamic → dynamic)
  double beam_half_angle = 0.01; // β_h, rad
  double eps_a = 0.01;           // ε_A: range-proportional sensor error
  double eps_d = 0.01;           // ε_D: fixed sensor error, m
  // wiln's correction for surfaces seen at grazing incidence (docs/mapping.md): for a map point on a reliable
  // surface (valid normal, neighbourhood radius ≤ 4ρ) the beam is compared with the place where it crosses the
  // point's tangent plane, and a beam that crosses it farther than 2·max(ρ, r_k) from the point says nothing
  // about the point. false: ALGORITHMS.md §4 exactly (the point itself is compared with the hit), which erodes
  // flat ground between lidar rings.
  bool surface_aware = true;
};

// How the ICP reference (a registration::Reference over the local map) is refreshed; docs/mapping.md.
struct ReferenceSnapshotOptions {
  // Points farther than this from the sensor at snapshot time are left out (0 = the whole local map). Must cover
  // the reading radius r plus the matcher's d_max plus the distance driven until the next snapshot.
  double radius = 100.0;           // m
  // A new snapshot is taken when the map changed, or (cropped snapshots) when the sensor moved this far from
  // the last snapshot's centre.
  double rebuild_distance = 10.0;  // m
  // Teach: while the map changes, a new snapshot is asked for once every this many sweeps, whatever the update
  // condition (1 = after every sweep that changed the map). A
  // build over a forest map takes ≈ 4 sweeps of CPU, so at 1 the builder never rests and costs a second core
  // as much as the rest of the teach; the snapshot the ICP uses is a few sweeps old either way (docs/mapping.md
  // measures both). Loading or unloading cells always asks at once.
  int rebuild_every = 8;
  bool background = true;          // build in a background thread (false: synchronously in update())
};

struct MappingConfig {
  double min_distance_new_point = 0.1;  // ρ (Table 1)
  double cell_size = 20.0;              // v_s (Table 1)
  double sensor_range = 80.0;           // r: the reading radius filter's; also the dynamic filter's and the voxel
                                        // manager's range (§3.3)
  int buffer_cells = 2;                 // cells kept on each side of the sensor range (§3.3, Fig. 4)
  int rewindow_cells = 2;               // re-window only after a window bound moved this many cells (§3.3)
  NormalOptions surface_normals;
  DynamicFilterOptions dynamic_filter;
  UpdateCondition update_condition = UpdateCondition::EveryScan;
  double update_value = 0.0;            // m, s or overlap ratio, by condition
  ReferenceSnapshotOptions reference;
  // Teach: the map update of a sweep runs on a worker while the next sweep registers (MapUpdateWorker); false:
  // inside that sweep's processing, before its pose is returned.
  bool background_update = true;
  // Filters applied to every scan before it enters the map, in the sensor frame: the robot-body boxes. Points
  // beyond sensor_range are never inserted (the radius filter is implied). When the YAML has no
  // `input_filters`, these are Table 1's b_1 and b_2 and `input_filters_given` is false (see
  // resolve_shared_parameters).
  registration::ReadingFilterChain input_filters;
  bool input_filters_given = false;
};

// Table 1's robot-body boxes b_1, b_2 (the default input filters).
registration::ReadingFilterChain table1_body_filters();

// Reads the `mapping` section (absent keys take the defaults above). Throws ConfigError naming the key.
MappingConfig read_mapping_config(config::Section mapping);

// Ties the mapping section to the registration section it runs beside; Table 1 parameters that both name are
// one parameter:
//  - r (§3.2's radius filter and §3.3's sensor range): a chain whose radius filter disagrees with sensor_range
//    is a ConfigError;
//  - n_n (the map's normals, and those computed for a reference that comes without normals: a map built here
//    must match what `wiln register` computes for the same cloud): surface_normals knn and
//    min_planarity_ratio must be equal in both;
// and when the mapping section gave no input_filters, the chain's bounding boxes (the robot body) are used.
void resolve_shared_parameters(MappingConfig& mapping, const registration::IcpConfig& registration);

}  // namespace wiln::mapping
