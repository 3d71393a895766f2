# Moving obstacles cross the team's path at different speeds (0.05–0.15 m/s, slower than the
# robots' 0.2 m/s), so the robots' velocity estimates decide whether they wait, pass in front or
# go behind. N = 4 in the Table I square, seen with their own lidar (360 beams, σ = 0.01 m).
# Paper values as in the Table I files (d_safe = 0.1 m, d_obs,safe = 0.08 m, goal [1.5, 0]).
name: crossing_obstacles
dt_s: 0.1
steps: 1000
seed: 1
goal_m: [1.5, 0.0]
goal_tolerance_m: 0.05
sensing_range_m: 1.5
perception: lidar
lidar: {beams: 360, max_range_m: 1.5, range_noise_m: 0.01}
robots:
  radius_m: 0.045
  max_speed_mps: 0.2
  dynamics: single_integrator
  starts: [[-1.5, -0.2], [-1.1, -0.2], [-1.1, 0.2], [-1.5, 0.2]]
formation:
  offsets_m: [[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]]
  edges: [[0, 1], [1, 2], [2, 3], [3, 0]]
communication:
  range_m: 1.2
obstacles:
  # Three blocks shuttle north-south across the path, each at its own speed and phase.
  - name: slow_crosser
    vertices_m: [[-0.5, 0.9], [-0.3, 0.9], [-0.3, 1.1], [-0.5, 1.1]]
    motion: {type: waypoints, waypoints_m: [[0, 0], [0, -2.0]], speed_mps: 0.05}
  - name: medium_crosser
    vertices_m: [[0.2, -1.1], [0.4, -1.1], [0.4, -0.9], [0.2, -0.9]]
    motion: {type: waypoints, waypoints_m: [[0, 0], [0, 2.0]], speed_mps: 0.1}
  - name: fast_crosser
    vertices_m: [[0.9, 0.9], [1.1, 0.9], [1.1, 1.1], [0.9, 1.1]]
    motion: {type: waypoints, waypoints_m: [[0, 0], [0, -2.0]], speed_mps: 0.15}
controller: composed
controllers:
  composed:
    robot_distance_m: 0.1    # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
  distributed_cbf:
    pair_distance_m: 0.1
    obstacle_margin_m: 0.08
