"""A drop-in for the Robotarium's single-integrator barrier certificate.

The Robotarium's `create_single_integrator_barrier_certificate(barrier_gain, safety_radius,
magnitude_limit)` returns `f(dxi, x) -> dxi`: it takes the velocities a script wants (2×N) and
the robots' states (2×N, or 3×N poses), and returns the nearest velocities that keep every pair
of robots at least `safety_radius` apart. `barrier_certificate` returns a function of the same
shape that runs one safeform controller per robot instead, each deciding from its own position,
the others' and its own wanted velocity, as it would on board:

    import safeform.robotarium
    si_barrier_cert = safeform.robotarium.barrier_certificate()   # the one line to swap
    dxi = si_barrier_cert(dxi, x)

With "distributed_cbf" each robot solves min ‖u − dxi_i‖² subject to 2 p_ijᵀ u ≥ −(γ/2) h_ij³,
h_ij = ‖p_i − p_j‖² − D_s², for every other robot j, and the speed octagon inscribed in
‖u‖ ≤ magnitude_limit: half of the Robotarium's centralised pair constraint each, so that two
robots applying it together meet the Robotarium's constraint. Velocities are pre-scaled to
magnitude_limit as the Robotarium does. A robot whose QP has no solution is stopped (zero
velocity), the controller's documented fallback.

The paper's controller ("composed") takes one too: `composed_certificate()` filters the wanted
velocities through its QP instead (docs/python.md).
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from . import _safeform

Certificate = Callable[[np.ndarray, np.ndarray], np.ndarray]


def barrier_certificate(
    controller: str = "distributed_cbf",
    barrier_gain: Optional[float] = None,
    safety_radius: float = 0.17,
    magnitude_limit: float = 0.2,
    time_step_s: float = 0.033,
) -> Certificate:
    """A barrier certificate `f(dxi, x) -> dxi` running `controller` on every robot.

    Args:
        controller: a controller that takes a wanted velocity: "distributed_cbf" (the
            Robotarium's pair barrier, per robot) or "composed" (the paper's controller as a
            filter: composed_certificate).
        barrier_gain: distributed_cbf's γ of the cubic pair barrier [1/(m⁶·s)], > 0 (default
            the Robotarium's 100). composed's pair barrier is linear in h, with its own gain
            (`robot_gain` [1/s] of ControllerParams, docs/scenario-format.md): giving
            barrier_gain with composed is an error, not silently ignored.
        safety_radius: the centre-to-centre distance kept [m], > 0 (0.17): distributed_cbf's
            D_s, composed's d_min.
        magnitude_limit: the speed limit [m/s], > 0 (0.2).
        time_step_s: the period between calls [s], > 0 (the Robotarium's 0.033): composed's
            tolerances, gates and timeouts run on it.

    The returned function raises safeform.Error for arrays of the wrong shape, and keeps one
    controller per robot between calls (built on the first call, again when N changes).
    """
    if controller == "composed":
        if barrier_gain is not None:
            raise _safeform.Error(
                "barrier_gain is distributed_cbf's cubic pair gain; composed's pair barrier has "
                "its own (robot_gain [1/s])")
        params = _safeform.ControllerParams(composed={"robot_distance_m": float(safety_radius)})
    else:
        gain = 100.0 if barrier_gain is None else float(barrier_gain)
        params = _safeform.ControllerParams(
            distributed_cbf={"pair_gain": gain, "pair_distance_m": float(safety_radius)})
    if not magnitude_limit > 0.0:
        raise _safeform.Error(f"magnitude_limit must be > 0 (got {magnitude_limit})")
    if not time_step_s > 0.0:
        raise _safeform.Error(f"time_step_s must be > 0 (got {time_step_s})")
    probe_team = _safeform.Team([[0.0, 0.0]], [], [0.0, 0.0], max_speed_mps=magnitude_limit)
    if not _safeform.Controller.create(controller, 0, probe_team, params).takes_nominal:
        raise _safeform.Error(
            f"{controller} does not take a wanted velocity; the barrier certificate needs one "
            "that does (distributed_cbf, composed)")
    controllers: list[_safeform.Controller] = []
    calls = [0]

    def certificate(dxi: np.ndarray, x: np.ndarray) -> np.ndarray:
        dxi = np.asarray(dxi, dtype=float)
        x = np.asarray(x, dtype=float)
        if dxi.ndim != 2 or dxi.shape[0] != 2:
            raise _safeform.Error(f"dxi must be 2×N velocities (got shape {dxi.shape})")
        n = dxi.shape[1]
        if x.ndim != 2 or x.shape[0] not in (2, 3) or x.shape[1] != n:
            raise _safeform.Error(f"x must be 2×N or 3×N states for N = {n} (got shape {x.shape})")
        if len(controllers) != n:
            team = _safeform.Team(np.zeros((n, 2)), [], [0.0, 0.0],
                                  robot_radius_m=0.5 * float(safety_radius),
                                  max_speed_mps=float(magnitude_limit),
                                  communication_range_m=float("inf"))
            controllers[:] = [_safeform.Controller.create(controller, i, team, params)
                              for i in range(n)]
        positions = np.ascontiguousarray(x[:2].T)
        safe = np.zeros_like(dxi)
        for i, robot in enumerate(controllers):
            others = np.delete(positions, i, axis=0)
            out = robot.step(_safeform.AgentInput(
                robot=i, time_s=calls[0] * float(time_step_s), position_m=positions[i],
                sensed_robots_m=others,
                nominal_mps=dxi[:, i]))
            safe[:, i] = out.command_mps
        calls[0] += 1
        return safe

    return certificate


def composed_certificate(
    safety_radius: float = 0.17,
    magnitude_limit: float = 0.2,
    time_step_s: float = 0.033,
) -> Certificate:
    """The paper's controller as a Robotarium barrier certificate: barrier_certificate with
    "composed". Each robot filters its wanted velocity through composed's QP: H1 safety rows for
    the other robots (split responsibility, d_min = safety_radius), the behavior tree choosing
    the mode and the gates as ever, but no goal CLF, termination, detour or guidance (the wanted
    velocity is the mission; docs/python.md)."""
    return barrier_certificate("composed", None, safety_radius, magnitude_limit, time_step_s)
