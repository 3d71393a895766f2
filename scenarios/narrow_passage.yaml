# The paper's Fig. 3 "narrow passage": a cluster of polygons on the left of the workspace and two
# moving rectangles forming a corridor on the right. N = 4 in a square, offsets ±0.2 m.
name: narrow_passage
dt_s: 0.1          # the paper gives no period; 0.1 s makes 1000 steps a 100 s horizon (Table I)
steps: 1000
seed: 1
goal_m: [1.5, 0.0] # the paper's goal; with ±0.2 m offsets the slots reach x = 1.7, so the
                   # workspace is taken as x ∈ [-1.8, 1.8] rather than the stated 3 m × 3 m
goal_tolerance_m: 0.05
sensing_range_m: 1.5
robots:
  # d_safe = 0.1 m between robot centres in the paper; a radius of 0.045 m keeps two robots at
  # that distance 1 cm apart (the Robotarium's 0.11 m diameter would already touch at 0.11 m).
  radius_m: 0.045
  max_speed_mps: 0.2
  dynamics: single_integrator
  starts: [[-1.6, -0.2], [-1.2, -0.2], [-1.2, 0.2], [-1.6, 0.2]]
formation:
  offsets_m: [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
  edges: [[0, 1], [1, 2], [2, 3], [3, 0]]
communication:
  range_m: 1.2
obstacles:
  - name: cluster_a
    vertices_m: [[-0.7, 0.35], [-0.45, 0.3], [-0.4, 0.6], [-0.65, 0.7]]
  - name: cluster_b
    vertices_m: [[-0.75, -0.7], [-0.45, -0.65], [-0.5, -0.35], [-0.8, -0.4]]
  - name: cluster_c
    vertices_m: [[-0.15, 0.0], [0.05, -0.1], [0.1, 0.1]]
  - name: corridor_top
    vertices_m: [[0.6, 0.3], [1.0, 0.3], [1.0, 0.5], [0.6, 0.5]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.15, period_s: 20.0}
  - name: corridor_bottom
    vertices_m: [[0.6, -0.5], [1.0, -0.5], [1.0, -0.3], [0.6, -0.3]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.15, period_s: 20.0, phase_rad: 3.14159}
perception: lidar  # the paper's setting; `--perception oracle` for the ablation
controller: composed
controllers:
  composed:
    robot_distance_m: 0.1    # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
  distributed_cbf:
    pair_distance_m: 0.1     # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
