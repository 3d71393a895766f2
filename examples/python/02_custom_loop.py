"""Drive the paper's controller from a loop of one's own: one robot, one block, the oracle.

Each step the robot is given what it senses (the block, when within range) and its state, and
the controller returns a velocity command; here a single integrator applies it. Swap the last
lines of the loop for a robot's driver to run the same controller on board.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/02_custom_loop.py
"""

import numpy as np

import safeform

team = safeform.Team(formation_offsets_m=[[0.0, 0.0]], formation_edges=[], goal_m=[1.0, 0.0],
                     robot_radius_m=0.05, max_speed_mps=0.2)
controller = safeform.Controller.create("composed", robot=0, team=team)
block = [[0.3, -0.15], [0.5, -0.15], [0.5, 0.1], [0.3, 0.1]]  # straddles the straight line
sensing_range_m = 1.5
dt_s = 0.1

position = np.array([-0.5, 0.0])
velocity = np.zeros(2)
closest = np.inf
for k in range(400):
    seen = []
    if safeform.geometry.signed_distance(block, position)["distance_m"] <= sensing_range_m:
        seen.append(safeform.ObstacleEstimate(block))
    out = controller.step(safeform.AgentInput(robot=0, time_s=k * dt_s, position_m=position,
                                              velocity_mps=velocity, obstacles=seen))
    velocity = np.asarray(out.command_mps)
    position = position + dt_s * velocity
    closest = min(closest, safeform.geometry.signed_distance(block, position)["distance_m"])
    if np.linalg.norm(position - team.goal_m) < 0.02:
        break
print(f"after {k + 1} steps: at {position.round(3)}, mode {out.mode}, "
      f"closest approach to the block's surface {closest:.3f} m (radius {team.robot_radius_m} m)")
