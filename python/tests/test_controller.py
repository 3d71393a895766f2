"""safeform.Controller in a loop written here: it must reproduce safeform.simulate's run."""

from __future__ import annotations

import numpy as np
import pytest

import safeform

# Three robots past two static blocks, the oracle, a lossless network without delay: everything a
# loop of one's own has to reproduce is written out below.
SCENE = """
name: python_loop
dt_s: 0.1
steps: 300
seed: 1
goal_m: [1.2, 0.0]
sensing_range_m: 1.5
robots:
  radius_m: 0.045
  max_speed_mps: 0.2
  dynamics: single_integrator
  starts: [[-1.2, -0.2], [-0.9, -0.2], [-1.05, 0.15]]
formation:
  offsets_m: [[-0.15, -0.1], [0.15, -0.1], [0.0, 0.15]]
  edges: [[0, 1], [1, 2], [2, 0]]
communication:
  range_m: 1.2
obstacles:
  - name: block_north
    vertices_m: [[-0.2, 0.35], [0.2, 0.35], [0.2, 0.6], [-0.2, 0.6]]
  - name: block_south
    vertices_m: [[0.3, -0.65], [0.6, -0.65], [0.6, -0.35], [0.3, -0.35]]
perception: oracle
controller: composed
"""


def own_loop(scenario: safeform.Scenario, controller: str, steps: int):
    """The simulator's loop for this scene: broadcast, exchange, sense, control, advance."""
    team = scenario.team
    n = team.size
    dt = scenario.dt_s
    obstacles = [
        [[-0.2, 0.35], [0.2, 0.35], [0.2, 0.6], [-0.2, 0.6]],
        [[0.3, -0.65], [0.6, -0.65], [0.6, -0.35], [0.3, -0.35]],
    ]
    controllers = [
        safeform.Controller.create(controller, i, team, scenario.controller_params) for i in range(n)
    ]
    neighbours = [sorted({b for a, b in team.formation_edges if a == i}
                         | {a for a, b in team.formation_edges if b == i}) for i in range(n)]
    points = np.array([[-1.2, -0.2], [-0.9, -0.2], [-1.05, 0.15]])
    velocities = np.zeros((n, 2))
    outboxes = [safeform.NeighborMessage() for _ in range(n)]
    positions = [points.copy()]
    for k in range(steps):
        t = k * dt
        messages = []
        for i in range(n):
            m = outboxes[i]
            m.sender, m.stamp_s = i, t
            m.position_m, m.velocity_mps = points[i].copy(), velocities[i].copy()
            messages.append(m)
        commands = np.zeros((n, 2))
        for i in range(n):
            def in_range(j: int, reach: float) -> bool:
                return bool(np.linalg.norm(points[i] - points[j]) <= reach)

            inbox = [messages[j] for j in neighbours[i] if in_range(j, team.communication_range_m)]
            beacons = [safeform.Beacon.of(messages[j]) for j in range(n)
                       if j != i and in_range(j, team.communication_range_m)]
            sensed = np.array([points[j] for j in range(n)
                               if j != i and in_range(j, scenario.sensing_range_m)]).reshape(-1, 2)
            seen = [safeform.ObstacleEstimate(o) for o in obstacles
                    if safeform.geometry.signed_distance(o, points[i])["distance_m"]
                    <= scenario.sensing_range_m]
            out = controllers[i].step(safeform.AgentInput(
                robot=i, time_s=t, position_m=points[i], velocity_mps=velocities[i],
                obstacles=seen, inbox=inbox, beacons=beacons, sensed_robots_m=sensed))
            assert out.status == "ok"
            commands[i] = out.command_mps
            outboxes[i] = out.outbox
        for i in range(n):
            u = commands[i]
            speed = np.linalg.norm(u)
            if speed > team.max_speed_mps * (1.0 + 1e-9):
                u = u * (team.max_speed_mps / speed)
            points[i] = points[i] + dt * u
            velocities[i] = u
        positions.append(points.copy())
    return np.array(positions)


@pytest.mark.parametrize("controller", ["composed", "distributed_cbf"])
def test_a_loop_of_ones_own_reproduces_simulate(controller: str):
    scenario = safeform.Scenario.parse(SCENE, "python_loop.yaml")
    steps = 250
    result = safeform.simulate(scenario, controller=controller, steps=steps)
    mine = own_loop(scenario, controller, len(result.t) - 1)
    assert mine.shape == result.positions.shape
    np.testing.assert_allclose(mine, result.positions, rtol=0, atol=1e-12)
    # The run moved: the loop is not comparing two teams standing still.
    assert np.linalg.norm(result.positions[-1] - result.positions[0], axis=1).min() > 0.5


def test_step_input_checks():
    scenario = safeform.Scenario.parse(SCENE, "python_loop.yaml")
    controller = safeform.Controller.create("composed", 1, scenario.team)
    assert controller.name == "composed" and controller.robot == 1
    with pytest.raises(safeform.Error, match="robot 1's"):
        controller.step(safeform.AgentInput(robot=0, time_s=0.0, position_m=[0.0, 0.0]))
    with pytest.raises(safeform.Error, match="unknown controller"):
        safeform.Controller.create("orca", 0, scenario.team)
    with pytest.raises(safeform.Error):
        safeform.ObstacleEstimate([[0.0, 0.0], [1.0, 0.0]])  # two vertices: no polygon
    out = controller.step(safeform.AgentInput(robot=1, time_s=0.0, position_m=[np.nan, 0.0]))
    assert out.status == "invalid_input"
    assert list(out.command_mps) == [0.0, 0.0]


def test_team_built_in_code():
    team = safeform.Team([[0.0, 0.0], [0.3, 0.0]], [(0, 1)], [1.0, 0.0], robot_radius_m=0.05)
    assert team.size == 2
    controller = safeform.Controller.create("distributed_cbf", 0, team)
    out = controller.step(safeform.AgentInput(robot=0, time_s=0.0, position_m=[0.0, 0.0]))
    assert out.status == "ok"
    assert out.command_mps[0] > 0.0  # toward its slot goal at (1, 0)


def scene_as_dict() -> dict:
    """SCENE above, built in code."""
    return {
        "name": "python_loop", "dt_s": 0.1, "steps": 300, "seed": 1, "goal_m": [1.2, 0.0],
        "sensing_range_m": 1.5,
        "robots": {"radius_m": 0.045, "max_speed_mps": 0.2, "dynamics": "single_integrator",
                   "starts": np.array([[-1.2, -0.2], [-0.9, -0.2], [-1.05, 0.15]])},
        "formation": {"offsets_m": [[-0.15, -0.1], [0.15, -0.1], [0.0, 0.15]],
                      "edges": [[0, 1], [1, 2], [2, 0]]},
        "communication": {"range_m": 1.2},
        "obstacles": [
            {"name": "block_north", "vertices_m": [[-0.2, 0.35], [0.2, 0.35], [0.2, 0.6], [-0.2, 0.6]]},
            {"name": "block_south", "vertices_m": [[0.3, -0.65], [0.6, -0.65], [0.6, -0.35], [0.3, -0.35]]},
        ],
        "perception": "oracle", "controller": "composed",
    }


def test_a_scenario_built_in_code_runs_as_its_file_does():
    from_text = safeform.simulate(safeform.Scenario.parse(SCENE, "python_loop.yaml"), steps=100)
    from_dict = safeform.simulate(safeform.Scenario.from_dict(scene_as_dict()), steps=100)
    np.testing.assert_array_equal(from_text.positions, from_dict.positions)
    fields = scene_as_dict()
    fields["robots"]["radius_m"] = -0.045
    with pytest.raises(safeform.ScenarioError, match=r"^<dict>:\d+: robots.radius_m"):
        safeform.Scenario.from_dict(fields)
    fields = scene_as_dict()
    fields["robots"]["wheels"] = 3
    with pytest.raises(safeform.ScenarioError, match="wheels"):
        safeform.Scenario.from_dict(fields)
