"""safeform.robotarium.barrier_certificate: the Robotarium's certificate shape, the C++
controller's velocities, an independent QP solve, and a swap that stays safe."""

from __future__ import annotations

import numpy as np
import pytest

import safeform
import safeform.robotarium

GAIN, RADIUS, LIMIT = 100.0, 0.17, 0.2


def octagon_rows(v_max: float):
    """The speed octagon as rows aᵀu ≥ b: normals −(cos θ_k, sin θ_k), θ_k = 2πk/8."""
    angles = 2.0 * np.pi * np.arange(8) / 8.0
    A = -np.stack([np.cos(angles), np.sin(angles)], axis=1)
    b = np.full(8, -v_max * np.cos(np.pi / 8.0))
    return A, b


def dense_reference(dxi: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Each robot's QP written out here and solved by the dense solver (not the one the
    controller uses)."""
    n = dxi.shape[1]
    positions = x[:2].T
    safe = np.zeros_like(dxi)
    speed_A, speed_b = octagon_rows(LIMIT)
    for i in range(n):
        wanted = dxi[:, i]
        if np.linalg.norm(wanted) > LIMIT:
            wanted = wanted * (LIMIT / np.linalg.norm(wanted))
        rows, rhs = [], []
        for j in range(n):
            if j == i:
                continue
            e = positions[i] - positions[j]
            h = e @ e - RADIUS**2
            rows.append(2.0 * e)
            rhs.append(-0.5 * GAIN * h**3)
        A = np.vstack([np.array(rows), speed_A])
        b = np.concatenate([np.array(rhs), speed_b])
        out = safeform.qp.solve(2.0 * np.eye(2), -2.0 * wanted, A, b)
        safe[:, i] = out["x"] if out["status"] == "solved" else 0.0
    return safe


def crowded(rng: np.random.Generator, n: int) -> np.ndarray:
    """n positions in a small box, some pairs near D_s: rows that bind."""
    while True:
        p = rng.uniform(-0.5, 0.5, size=(2, n))
        d = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=0) + 10 * np.eye(n)
        if d.min() > RADIUS * 1.02:
            return p


def test_velocities_equal_an_independent_solve_of_each_robots_qp():
    rng = np.random.default_rng(4)
    certificate = safeform.robotarium.barrier_certificate()
    changed = 0
    for _ in range(40):
        n = 6
        x = np.vstack([crowded(rng, n), rng.uniform(-np.pi, np.pi, size=(1, n))])
        dxi = rng.uniform(-0.3, 0.3, size=(2, n))
        safe = certificate(dxi, x)
        np.testing.assert_allclose(safe, dense_reference(dxi, x), atol=1e-9)
        changed += int(np.abs(safe - dxi).max() > 1e-6)
    assert changed > 20  # the certificate did change most of these


def test_velocities_equal_the_cpp_controllers_to_1e12():
    rng = np.random.default_rng(8)
    n = 5
    certificate = safeform.robotarium.barrier_certificate()
    team = safeform.Team(np.zeros((n, 2)), [], [0.0, 0.0], max_speed_mps=LIMIT,
                         communication_range_m=float("inf"))
    params = safeform.ControllerParams(distributed_cbf={"pair_gain": GAIN, "pair_distance_m": RADIUS})
    robots = [safeform.Controller.create("distributed_cbf", i, team, params) for i in range(n)]
    for _ in range(20):
        x = crowded(rng, n)
        dxi = rng.uniform(-0.25, 0.25, size=(2, n))
        safe = certificate(dxi, x)
        for i in range(n):
            others = np.delete(x.T, i, axis=0)
            out = robots[i].step(safeform.AgentInput(robot=i, time_s=0.0, position_m=x[:, i],
                                                     sensed_robots_m=others, nominal_mps=dxi[:, i]))
            np.testing.assert_allclose(safe[:, i], out.command_mps, rtol=0, atol=1e-12)


def test_a_swap_through_the_certificate_stays_apart():
    # The Robotarium's loop: a position controller's dxi, the certificate, 0.033 s Euler steps.
    n, dt = 8, 0.033
    angles = 2.0 * np.pi * np.arange(n) / n
    x = 0.8 * np.vstack([np.cos(angles), np.sin(angles)])
    goals = -x
    certificate = safeform.robotarium.barrier_certificate()
    closest = np.inf
    for _ in range(1500):
        dxi = goals - x
        norms = np.linalg.norm(dxi, axis=0)
        dxi = dxi * np.minimum(1.0, 0.15 / np.maximum(norms, 1e-12))
        dxi = certificate(dxi, x)
        assert np.linalg.norm(dxi, axis=0).max() <= LIMIT + 1e-12
        x = x + dt * dxi
        d = np.linalg.norm(x[:, :, None] - x[:, None, :], axis=0) + 10 * np.eye(n)
        closest = min(closest, d.min())
    assert closest >= RADIUS - 1e-3
    # A perfectly symmetric swap ends in the ring deadlock of every pure CBF filter (the
    # Robotarium's too): the robots close in to the ring where the pair rows bind, and stop there.
    # They are not frozen at the start.
    assert (1.6 - np.linalg.norm(goals - x, axis=0)).min() > 0.4


def test_shapes_and_controllers_are_checked():
    certificate = safeform.robotarium.barrier_certificate()
    with pytest.raises(safeform.Error, match="2×N velocities"):
        certificate(np.zeros((3, 4)), np.zeros((2, 4)))
    with pytest.raises(safeform.Error, match="2×N or 3×N states"):
        certificate(np.zeros((2, 4)), np.zeros((2, 3)))
    with pytest.raises(safeform.Error, match="rigid_elastic does not take a wanted velocity"):
        safeform.robotarium.barrier_certificate(controller="rigid_elastic")
    with pytest.raises(safeform.Error, match="barrier_gain is distributed_cbf's"):
        safeform.robotarium.barrier_certificate(controller="composed", barrier_gain=100.0)
    with pytest.raises(safeform.Error, match="time_step_s must be > 0"):
        safeform.robotarium.composed_certificate(time_step_s=0.0)
    with pytest.raises(safeform.Error, match="pair_distance_m"):
        safeform.robotarium.barrier_certificate(safety_radius=-1.0)


def test_controller_params_are_set_by_name_and_checked():
    params = safeform.ControllerParams(composed={"robot_distance_m": 0.12, "compose_rows": True})
    assert params.of("composed")["robot_distance_m"] == 0.12
    assert params.of("composed")["compose_rows"] is True
    assert params.of("distributed_cbf")["pair_gain"] == 100.0  # the default
    with pytest.raises(safeform.Error, match="unknown parameter 'gain'"):
        safeform.ControllerParams(distributed_cbf={"gain": 1.0})
    with pytest.raises(safeform.Error, match="reserved_rows: expected an integer, got float"):
        safeform.ControllerParams(distributed_cbf={"reserved_rows": 1.5})


def test_a_wanted_velocity_is_refused_by_controllers_that_do_not_take_one():
    team = safeform.Team([[0.0, 0.0]], [], [1.0, 0.0])
    assert safeform.Controller.create("composed", 0, team).takes_nominal
    robot = safeform.Controller.create("rigid_elastic", 0, team)
    assert not robot.takes_nominal
    out = robot.step(safeform.AgentInput(robot=0, time_s=0.0, position_m=[0.0, 0.0],
                                         nominal_mps=[0.1, 0.0]))
    assert out.status == "invalid_input"
    assert list(out.command_mps) == [0.0, 0.0]


def spread(rng, n: int) -> np.ndarray:
    """n points in the Robotarium's arena at least 0.3 m apart, 2×N."""
    points: list = []
    while len(points) < n:
        p = rng.uniform([-1.4, -0.8], [1.4, 0.8])
        if all(np.linalg.norm(p - q) > 0.3 for q in points):
            points.append(p)
    return np.array(points).T


def test_the_composed_certificate_equals_the_cpp_controllers_to_1e12():
    # The same controllers stepped directly, call after call (composed keeps state: tolerances,
    # gates, its tree), on the certificate's time stamps.
    rng = np.random.default_rng(5)
    n, dt = 6, 0.033
    certificate = safeform.robotarium.composed_certificate()
    team = safeform.Team(np.zeros((n, 2)), [], [0.0, 0.0], robot_radius_m=0.5 * RADIUS,
                         max_speed_mps=LIMIT, communication_range_m=float("inf"))
    params = safeform.ControllerParams(composed={"robot_distance_m": RADIUS})
    robots = [safeform.Controller.create("composed", i, team, params) for i in range(n)]
    x, goals = spread(rng, n), spread(rng, n)
    changed = 0
    for k in range(300):
        dxi = goals - x
        safe = certificate(dxi, x)
        for i in range(n):
            others = np.delete(x.T, i, axis=0)
            out = robots[i].step(safeform.AgentInput(robot=i, time_s=k * dt, position_m=x[:, i],
                                                     sensed_robots_m=others, nominal_mps=dxi[:, i]))
            np.testing.assert_allclose(safe[:, i], out.command_mps, rtol=0, atol=1e-12)
        clipped = dxi * np.minimum(1.0, LIMIT / np.maximum(np.linalg.norm(dxi, axis=0), 1e-12))
        changed += int(np.abs(safe - clipped).max() > 1e-6)
        x = x + dt * safe
    assert changed > 10  # it filtered on many calls, not only saturated


@pytest.mark.parametrize("seed", [1, 3, 8])
def test_scripts_through_the_composed_certificate_arrive_apart(seed):
    # Random goals, the scripts' own proportional velocities: without a certificate these collide
    # (examples/python/03_robotarium_certificate.py measures it for seed 3).
    rng = np.random.default_rng(seed)
    n, dt = 8, 0.033
    x, goals = spread(rng, n), spread(rng, n)
    certificate = safeform.robotarium.composed_certificate()
    closest = np.inf
    for k in range(3000):
        dxi = certificate(goals - x, x)
        assert np.linalg.norm(dxi, axis=0).max() <= LIMIT + 1e-9
        x = x + dt * dxi
        d = np.linalg.norm(x[:, :, None] - x[:, None, :], axis=0) + 10 * np.eye(n)
        closest = min(closest, d.min())
        if np.linalg.norm(goals - x, axis=0).max() < 0.05:
            break
    assert closest >= RADIUS - 1e-3
    assert np.linalg.norm(goals - x, axis=0).max() < 0.05, f"not arrived after {k + 1} steps"
