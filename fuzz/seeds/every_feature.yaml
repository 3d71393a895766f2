# Fuzz seed: one scenario that uses every section of the format (docs/scenario-format.md), small
# enough to mutate quickly: a unicycle team, a prior map, movers of every kind, faults, beacons,
# a tree file and every controller's parameter block.
name: every_feature
dt_s: 0.1
steps: 50
seed: 7
stop_at_goal: true
goal_m: [1.0, 0.0]
goal_tolerance_m: 0.05
goal_mode: every_slot
progress_m: 0.05
no_progress_s: 20
sensing_range_m: 1.5
perception: lidar
lidar: {beams: 90, field_of_view_rad: 6.0, max_range_m: 1.5, range_noise_m: 0.01, dropout_probability: 0.1}
robots:
  radius_m: 0.045
  max_speed_mps: 0.2
  dynamics: unicycle
  unicycle: {projection_distance_m: 0.05, wheel_radius_m: 0.016, axle_length_m: 0.105, max_wheel_speed_radps: 12.5}
  starts: [[-1.0, -0.2, 0.0], [-1.0, 0.2, 1.57], [-1.4, 0.0, -1.57]]
formation:
  offsets_m: &slots [[0.0, -0.2], [0.0, 0.2], [-0.4, 0.0]]
  edges: [[0, 1], [1, 2], [2, 0]]
communication: {range_m: 1.2, delay_steps: 1, drop_probability: 0.05, beacons: false}
faults:
  - {robot: 2, halt_at_s: 3.0}
map:
  - name: known_wall
    vertices_m: [[0.0, 0.5], [0.1, 0.5], [0.1, 1.0], [0.0, 1.0]]
  - vertices_m: [[0.3, -1.0], [0.4, -1.0], [0.4, -0.6]]
obstacles:
  - name: wall
    vertices_m: &wall [[0.0, 0.5], [0.1, 0.5], [0.1, 1.0], [0.0, 1.0]]
    motion: {type: fixed}
  - name: drifter
    vertices_m: [[0.5, -0.9], [0.6, -0.9], [0.6, -0.8], [0.5, -0.8]]
    motion: {type: constant_velocity, velocity_mps: [0.0, 0.05]}
  - name: patrol
    vertices_m: [[-0.3, 0.8], [-0.2, 0.8], [-0.25, 0.9]]
    motion: {type: waypoints, waypoints_m: [[0, 0], [0, -0.3], [0.2, -0.3]], speed_mps: 0.1}
  - name: swinger
    vertices_m: [[0.6, 0.6], [0.7, 0.6], [0.7, 0.7], [0.6, 0.7]]
    motion: {type: oscillation, axis: [1, 1], amplitude_m: 0.1, period_s: 4, phase_rad: 0.5}
controller: composed
controllers:
  composed: {robot_distance_m: 0.2, obstacle_margin_m: 0.08, tree_file: trees/straight_line.xml}
  distributed_cbf: {pair_distance_m: 0.2, obstacle_margin_m: 0.08}
  distributed_mpc: {horizon_steps: 5}
  rigid_elastic: {}
