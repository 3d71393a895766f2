# After the paper's Fig. 5 ("static obstacles with unknown geometry"): N = 8 robots in a circle
# of radius 0.3 m cross a field of static obstacles that include non-convex ones, an L and a U,
# each observable only from some sides. The robots see them with their own lidar (360 beams,
# σ = 0.01 m); the estimates build up as the team moves. Paper values as in the Table I files
# (d_safe = 0.1 m between centres, d_obs,safe = 0.08 m, goal [1.5, 0], dt = 0.1 s).
name: unknown_geometry_n8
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
  starts: [[-1, 0], [-1.0879, 0.2121], [-1.3, 0.3], [-1.5121, 0.2121], [-1.6, 0], [-1.5121, -0.2121], [-1.3, -0.3], [-1.0879, -0.2121]]
formation:
  offsets_m: [[0.3, 0], [0.2121, 0.2121], [0, 0.3], [-0.2121, 0.2121], [-0.3, 0], [-0.2121, -0.2121], [-0, -0.3], [0.2121, -0.2121]]
  edges: [[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 7], [7, 0]]
communication:
  range_m: 1.2
obstacles:
  # An L north of the path: its long arm runs along the path, its short arm hangs toward it.
  - name: l_north
    vertices_m: [[-0.5, 0.55], [0.4, 0.55], [0.4, 0.7], [-0.35, 0.7], [-0.35, 1.0], [-0.5, 1.0]]
  # A U south of the path, opening to the south-east: from the path only its closed side shows.
  - name: u_south
    vertices_m: [[0.0, -0.55], [0.6, -0.55], [0.6, -0.7], [0.15, -0.7], [0.15, -1.0], [0.6, -1.0], [0.6, -1.15], [0.0, -1.15]]
  # A small block in the middle of the field.
  - name: block
    vertices_m: [[0.55, 0.05], [0.75, 0.05], [0.75, 0.25], [0.55, 0.25]]
controller: composed
controllers:
  composed:
    robot_distance_m: 0.1    # the paper's d_safe between robot centres
    obstacle_margin_m: 0.08  # the paper's d_obs,safe
  distributed_cbf:
    pair_distance_m: 0.1
    obstacle_margin_m: 0.08
