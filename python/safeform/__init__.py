"""safeform: safe multi-robot formation control (the paper's controller, its baselines and the
simulator), from Python. SI units throughout: metres, seconds, radians, m/s.

    import safeform
    scenario = safeform.Scenario.load("scenarios/narrow_passage.yaml")
    result = safeform.simulate(scenario, perception="oracle")
    result.positions.shape  # (T, N, 2)
    result.metrics["collisions"]

A loop of your own (or a robot) calls one robot's controller directly:

    controller = safeform.Controller.create("composed", 0, scenario.team, scenario.controller_params)
    out = controller.step(safeform.AgentInput(robot=0, time_s=0.0, position_m=[-1.5, -0.2]))
    out.command_mps, out.status, out.mode
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from . import _safeform, geometry, qp, robotarium
from ._safeform import (
    AgentInput,
    Beacon,
    Controller,
    ControllerParams,
    Error,
    NeighborMessage,
    ObstacleEstimate,
    Scenario,
    ScenarioError,
    StepResult,
    Team,
)

__all__ = [
    "AgentInput",
    "Beacon",
    "Controller",
    "ControllerParams",
    "Error",
    "NeighborMessage",
    "ObstacleEstimate",
    "Scenario",
    "ScenarioError",
    "SimulationResult",
    "StepResult",
    "Team",
    "geometry",
    "qp",
    "robotarium",
    "simulate",
]


@dataclass(frozen=True)
class SimulationResult:
    """One run: samples at every instant, and its metrics as metrics.json has them.

    Attributes:
        t: instants [s], shape [T] (the last one is the final state).
        positions: body positions [m], shape [T, N, 2].
        headings: body headings [rad], shape [T, N].
        commands: velocity commands [m/s], shape [T, N, 2] (zero at the final state).
        modes: each robot's controller mode at each instant, [T][N] ("final" at the end).
        metrics: the keys and values of metrics.json (docs/metrics.md).
        stop_reason: why the run ended ("goal_reached", "step_limit", ...).
    """

    t: np.ndarray
    positions: np.ndarray
    headings: np.ndarray
    commands: np.ndarray
    modes: list[list[str]]
    metrics: dict[str, Any]
    stop_reason: str


def simulate(
    scenario: Scenario,
    controller: Optional[str] = None,
    perception: Optional[str] = None,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    threads: int = 1,
) -> SimulationResult:
    """Runs `scenario` as `safeform run` does, with the same options, and returns its record.

    Args:
        scenario: a loaded or parsed Scenario (left unchanged).
        controller: "composed", "distributed_cbf", "distributed_mpc" or "rigid_elastic";
            None: the scenario's own.
        perception: "oracle" or "lidar"; None: the scenario's own.
        seed: random seed (>= 0); None: the scenario's.
        steps: step limit (>= 1); None: the scenario's.
        threads: robots of a step on this many threads (0: one per core); the run is the same
            for any number.

    The GIL is released while the run goes on. Bad arguments raise safeform.Error.
    """
    arrays = _safeform._simulate(scenario, controller, perception, seed, steps, threads)
    return SimulationResult(
        t=np.asarray(arrays.t),
        positions=np.asarray(arrays.positions),
        headings=np.asarray(arrays.headings),
        commands=np.asarray(arrays.commands),
        modes=arrays.modes,
        metrics=json.loads(arrays.metrics_json),
        stop_reason=arrays.stop_reason,
    )
