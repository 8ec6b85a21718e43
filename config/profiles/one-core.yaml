# One-core profile: what changes from Table 1 (config/wiln.yaml) so that a repeat sweep costs ≈ 10 ms and a
# teach sweep ≈ 60 ms on one core of a 2-core VM (BENCHMARKS.md, "One-core profile"). Every other key keeps its
# Table 1 default. Use: `wiln teach|repeat|demo --config config/profiles/one-core.yaml`, the same file for the
# teach and its repeats (the map's density is set at teach time).
registration:
  reading_filters:                 # Table 1's chain with fewer reading points
    - bounding_box:                # b_1
        {x_min: -1.5, x_max: 0.5, y_min: -1.0, y_max: 1.0, z_min: -1.0, z_max: 0.5, remove_inside: true}
    - bounding_box:                # b_2
        {x_min: -10.0, x_max: -1.5, y_min: -2.5, y_max: 2.5, z_min: -1.0, z_max: 1.0, remove_inside: true}
    - random_sampling:             # η_s 0.15 instead of 0.7: ≈ 8 000 of an RS-32 sweep's points instead of 38 000
        {ratio: 0.15, seed: 0}
    - radius:                      # r
        {max_radius: 80.0, min_radius: 0.0}
mapping:
  min_distance_new_point: 0.2      # ρ 0.2 m instead of 0.1 m: ≈ 1/3 of the map points, so a third of the dynamic
                                   # filter's and the normals' work per update
