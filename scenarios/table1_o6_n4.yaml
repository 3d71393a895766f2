# Table I scenario: O = 6 moving obstacles, N = 4 robots (square, offsets ±0.2 m).
# Parameters the paper states are kept (d_safe = 0.1 m, d_obs,safe = 0.08 m, goal [1.5, 0],
# 1000 steps); dt = 0.1 s makes the horizon 100 s. Moving obstacles are 0.2 m squares in three
# columns across the team's path; each column's two squares oscillate together, leaving a 0.5 m
# door between them that slides up and down. Two fixed blocks sit beside the path.
name: table1_o6_n4
dt_s: 0.1
steps: 1000
seed: 1
goal_m: [1.5, 0.0]
goal_tolerance_m: 0.05
sensing_range_m: 1.5
robots:
  radius_m: 0.045  # keeps robots at d_safe = 0.1 m (centres) 1 cm apart
  max_speed_mps: 0.2
  dynamics: single_integrator
  starts: [[-1.5, -0.2], [-1.1, -0.2], [-1.1, 0.2], [-1.5, 0.2]]
formation:
  offsets_m: [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
  edges: [[0, 1], [1, 2], [2, 3], [3, 0]]
communication:
  range_m: 1.2
obstacles:
  - name: block_north
    vertices_m: [[-0.4, 1.05], [-0.1, 1.0], [-0.05, 1.25], [-0.35, 1.3]]
  - name: block_south
    vertices_m: [[0.3, -1.25], [0.6, -1.3], [0.65, -1.05], [0.35, -1.0]]
  - name: mover_0
    vertices_m: [[-0.45, 0.25], [-0.25, 0.25], [-0.25, 0.45], [-0.45, 0.45]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.3, period_s: 16, phase_rad: 0.0}
  - name: mover_1
    vertices_m: [[-0.45, -0.45], [-0.25, -0.45], [-0.25, -0.25], [-0.45, -0.25]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.3, period_s: 16, phase_rad: 0.0}
  - name: mover_2
    vertices_m: [[0.15, 0.25], [0.35, 0.25], [0.35, 0.45], [0.15, 0.45]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.3, period_s: 18, phase_rad: 2.0}
  - name: mover_3
    vertices_m: [[0.15, -0.45], [0.35, -0.45], [0.35, -0.25], [0.15, -0.25]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.3, period_s: 18, phase_rad: 2.0}
  - name: mover_4
    vertices_m: [[0.75, 0.25], [0.95, 0.25], [0.95, 0.45], [0.75, 0.45]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.3, period_s: 20, phase_rad: 4.0}
  - name: mover_5
    vertices_m: [[0.75, -0.45], [0.95, -0.45], [0.95, -0.25], [0.75, -0.25]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.3, period_s: 20, phase_rad: 4.0}
perception: lidar  # the paper's setting; `--perception oracle` for the ablation
controller: composed
controllers:
  composed:
    robot_distance_m: 0.1    # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
  distributed_cbf:
    pair_distance_m: 0.1     # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
