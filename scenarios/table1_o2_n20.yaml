# Table I scenario: O = 2 moving obstacles, N = 20 robots (circle of radius 0.6 m).
# Parameters the paper states are kept (d_safe = 0.1 m, d_obs,safe = 0.08 m, goal [1.5, 0],
# 1000 steps); dt = 0.1 s makes the horizon 100 s. Moving obstacles are 0.2 m squares
# oscillating across the team's path; two fixed blocks sit beside it.
name: table1_o2_n20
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
  starts: [[-0.7, 0], [-0.7294, 0.1854], [-0.8146, 0.3527], [-0.9473, 0.4854], [-1.1146, 0.5706], [-1.3, 0.6], [-1.4854, 0.5706], [-1.6527, 0.4854], [-1.7854, 0.3527], [-1.8706, 0.1854], [-1.9, 0], [-1.8706, -0.1854], [-1.7854, -0.3527], [-1.6527, -0.4854], [-1.4854, -0.5706], [-1.3, -0.6], [-1.1146, -0.5706], [-0.9473, -0.4854], [-0.8146, -0.3527], [-0.7294, -0.1854]]
formation:
  offsets_m: [[0.6, 0], [0.5706, 0.1854], [0.4854, 0.3527], [0.3527, 0.4854], [0.1854, 0.5706], [0, 0.6], [-0.1854, 0.5706], [-0.3527, 0.4854], [-0.4854, 0.3527], [-0.5706, 0.1854], [-0.6, 0], [-0.5706, -0.1854], [-0.4854, -0.3527], [-0.3527, -0.4854], [-0.1854, -0.5706], [-0, -0.6], [0.1854, -0.5706], [0.3527, -0.4854], [0.4854, -0.3527], [0.5706, -0.1854]]
  edges: [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 7], [7, 8], [8, 9], [9, 10], [10, 11], [11, 12], [12, 13], [13, 14], [14, 15], [15, 16], [16, 17], [17, 18], [18, 19], [19, 0]]
communication:
  range_m: 1.2
obstacles:
  - name: block_north
    vertices_m: [[-0.4, 1.05], [-0.1, 1.0], [-0.05, 1.25], [-0.35, 1.3]]
  - name: block_south
    vertices_m: [[0.3, -1.25], [0.6, -1.3], [0.65, -1.05], [0.35, -1.0]]
  - name: mover_0
    vertices_m: [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.6, period_s: 26, phase_rad: 0}
  - name: mover_1
    vertices_m: [[0.5, -0.1], [0.7, -0.1], [0.7, 0.1], [0.5, 0.1]]
    motion: {type: oscillation, axis: [0, 1], amplitude_m: 0.6, period_s: 28, phase_rad: 1.1}
perception: lidar  # the paper's setting; `--perception oracle` for the ablation
controller: composed
controllers:
  composed:
    robot_distance_m: 0.1    # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
  distributed_cbf:
    pair_distance_m: 0.1     # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
