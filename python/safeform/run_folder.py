"""Reading a run folder: the files `safeform run` and `safeform table1` write for one run
(docs/metrics.md lists every file and column). SI units throughout.

    run = safeform.run_folder.load("out/narrow_passage")
    run.positions.shape  # (T, N, 2)
    run.series["min_robot_obstacle_distance_m"]  # (T,)
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np


class RunFolderError(Exception):
    """A run folder that is missing a file or holds one that does not read: the message names the
    file, and the line and column where one is at fault."""


@dataclass(frozen=True)
class Estimates:
    """What the robots estimated (lidar), at the instants estimates.csv holds."""

    t: np.ndarray  #: recorded instants [s], (K,)
    #: outlines[k][i]: robot i's estimated obstacle outlines at t[k], each an (V, 2) array [m]
    outlines: List[List[List[np.ndarray]]]


@dataclass(frozen=True)
class RunFolder:
    """One run's files, read into numpy arrays (T instants, N robots, E formation edges)."""

    path: Path
    world: Dict[str, Any]  #: world.json
    metrics: Dict[str, Any]  #: metrics.json
    t: np.ndarray  #: instants [s], (T,)
    positions: np.ndarray  #: body positions [m], (T, N, 2)
    headings: np.ndarray  #: [rad], (T, N)
    commands: np.ndarray  #: commanded velocities [m/s], (T, N, 2); zero at the final instant
    modes: List[List[str]]  #: modes[k][i], trajectory.csv's mode
    #: timeseries.csv's columns but t_s, (T,) each; NaN where a cell is empty
    series: Dict[str, np.ndarray]
    #: robots.csv's numeric columns but t_s and robot, (T, N) each; NaN where a cell is empty
    robots: Dict[str, np.ndarray]
    statuses: List[List[str]]  #: robots.csv's status, statuses[k][i] ("" at the final instant)
    #: formation.csv's numeric columns but t_s, i and j, (T, E) each; NaN where a cell is empty
    edges: Dict[str, np.ndarray]
    #: each obstacle's outline at each instant [m]: obstacles[o] is (T, V, 2)
    obstacles: List[np.ndarray]
    estimates: Optional[Estimates]  #: estimates.csv, when the run used lidar
    trace: Optional[List[Dict[str, Any]]]  #: trace_robot<N>.jsonl's steps, when there is one
    trace_robot: Optional[int]  #: the robot traced, when there is a trace

    @property
    def robot_count(self) -> int:
        return self.positions.shape[1]


def _read_json(path: Path) -> Dict[str, Any]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise RunFolderError(f"{path}: missing (a run folder from this safeform version has it)") \
            from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise RunFolderError(f"{path}:{e.lineno}: not JSON: {e.msg}") from None


def _read_csv(path: Path, header: List[str]) -> List[List[str]]:
    """The rows of `path` after its header, which must be `header`."""
    try:
        with path.open(newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise RunFolderError(f"{path}: missing (a run folder from this safeform version has it)") \
            from None
    if not rows or rows[0] != header:
        raise RunFolderError(f"{path}:1: the header is not {','.join(header)}")
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise RunFolderError(f"{path}:{n}: {len(row)} cells, not {len(header)}")
    return rows[1:]


def _number(path: Path, line: int, column: str, cell: str) -> float:
    if cell == "":
        return math.nan
    try:
        return float(cell)
    except ValueError:
        raise RunFolderError(f"{path}:{line}: {column}: '{cell}' is not a number") from None


def _columns(path: Path, header: List[str], rows: List[List[str]], names: List[str],
             shape: tuple) -> Dict[str, np.ndarray]:
    out = {}
    for name in names:
        c = header.index(name)
        values = [_number(path, n + 2, name, row[c]) for n, row in enumerate(rows)]
        out[name] = np.array(values, dtype=float).reshape(shape)
    return out


TRAJECTORY = ["t_s", "robot", "x_m", "y_m", "theta_rad", "ux_mps", "uy_mps", "mode"]
TIMESERIES = ["t_s", "min_robot_obstacle_distance_m", "min_static_obstacle_distance_m",
              "min_robot_robot_distance_m", "formation_error_m", "goal_distance_m", "contacts",
              "fallbacks", "max_safety_slack_m", "avg_solve_time_ms", "max_solve_time_ms",
              "avg_perception_time_ms"]
ROBOTS = ["t_s", "robot", "obstacle_clearance_m", "slot_distance_m", "status", "safety_slack_m",
          "solve_time_ms", "perception_time_ms"]
FORMATION = ["t_s", "i", "j", "distance_m", "desired_m", "tolerance_i_m", "tolerance_j_m"]
OBSTACLES = ["t_s", "obstacle", "dx_m", "dy_m"]
ESTIMATES = ["t_s", "robot", "estimate", "vertex", "x_m", "y_m"]


def load(path: str | Path) -> RunFolder:
    """Reads the run folder at `path`. Raises RunFolderError naming the file (and line) of the
    first problem."""
    root = Path(path)
    if not root.is_dir():
        raise RunFolderError(f"{root}: not a folder (a run folder of safeform run or table1)")
    world = _read_json(root / "world.json")
    metrics = _read_json(root / "metrics.json")
    n = len(world["formation_offsets_m"])

    trajectory_path = root / "trajectory.csv"
    rows = _read_csv(trajectory_path, TRAJECTORY)
    if n == 0 or len(rows) % n != 0:
        raise RunFolderError(f"{trajectory_path}: {len(rows)} rows are not whole instants of "
                             f"{n} robots (world.json)")
    instants = len(rows) // n
    for k in range(instants):
        for i in range(n):
            row = rows[k * n + i]
            if row[1] != str(i) or row[0] != rows[k * n][0]:
                raise RunFolderError(f"{trajectory_path}:{k * n + i + 2}: expected robot {i} at "
                                     f"t_s {rows[k * n][0]}")
    numbers = _columns(trajectory_path, TRAJECTORY, rows,
                       ["t_s", "x_m", "y_m", "theta_rad", "ux_mps", "uy_mps"], (instants, n))
    t = numbers["t_s"][:, 0]
    positions = np.stack([numbers["x_m"], numbers["y_m"]], axis=-1)
    commands = np.stack([numbers["ux_mps"], numbers["uy_mps"]], axis=-1)
    modes = [[rows[k * n + i][7] for i in range(n)] for k in range(instants)]

    def per_instant(file: str, header: List[str], per: int) -> List[List[str]]:
        p = root / file
        got = _read_csv(p, header)
        if len(got) != instants * per:
            raise RunFolderError(f"{p}: {len(got)} rows, not {instants} instants × {per} "
                                 f"(trajectory.csv)")
        return got

    series_rows = per_instant("timeseries.csv", TIMESERIES, 1)
    series = _columns(root / "timeseries.csv", TIMESERIES, series_rows, TIMESERIES[1:],
                      (instants,))
    robot_rows = per_instant("robots.csv", ROBOTS, n)
    robots = _columns(root / "robots.csv", ROBOTS, robot_rows,
                      ["obstacle_clearance_m", "slot_distance_m", "safety_slack_m",
                       "solve_time_ms", "perception_time_ms"], (instants, n))
    statuses = [[robot_rows[k * n + i][4] for i in range(n)] for k in range(instants)]
    e = len(world["formation_edges"])
    edge_rows = per_instant("formation.csv", FORMATION, e)
    edges = _columns(root / "formation.csv", FORMATION, edge_rows,
                     ["distance_m", "desired_m", "tolerance_i_m", "tolerance_j_m"],
                     (instants, e))

    obstacles = []
    offsets = {o: np.zeros((instants, 2)) for o, ob in enumerate(world["obstacles"])
               if not ob["static"]}
    obstacle_path = root / "obstacles.csv"
    obstacle_rows = per_instant("obstacles.csv", OBSTACLES, len(offsets))
    for n_row, row in enumerate(obstacle_rows):
        o = int(row[1])
        if o not in offsets:
            raise RunFolderError(f"{obstacle_path}:{n_row + 2}: obstacle {o} is not a moving "
                                 f"obstacle of world.json")
        offsets[o][n_row // max(1, len(offsets))] = [
            _number(obstacle_path, n_row + 2, "dx_m", row[2]),
            _number(obstacle_path, n_row + 2, "dy_m", row[3])]
    for o, ob in enumerate(world["obstacles"]):
        start = np.array(ob["vertices_m"], dtype=float)
        shift = offsets.get(o, np.zeros((instants, 2)))
        obstacles.append(start[None, :, :] + shift[:, None, :])

    estimates = None
    if (root / "estimates.csv").exists():
        estimates_path = root / "estimates.csv"
        times: List[float] = []
        outlines: List[List[List[List[List[float]]]]] = []
        for n_row, row in enumerate(_read_csv(estimates_path, ESTIMATES), start=2):
            t_k = _number(estimates_path, n_row, "t_s", row[0])
            if not times or t_k != times[-1]:
                times.append(t_k)
                outlines.append([[] for _ in range(n)])
            i, est, vertex = int(row[1]), int(row[2]), int(row[3])
            if not 0 <= i < n:
                raise RunFolderError(f"{estimates_path}:{n_row}: robot {i} is not in the team")
            polys = outlines[-1][i]
            if vertex == 0:
                polys.append([])
            if est != len(polys) - 1:
                raise RunFolderError(f"{estimates_path}:{n_row}: estimate {est} out of order")
            polys[-1].append([_number(estimates_path, n_row, "x_m", row[4]),
                              _number(estimates_path, n_row, "y_m", row[5])])
        estimates = Estimates(np.array(times), [[[np.array(p) for p in robot] for robot in k]
                                                for k in outlines])

    trace = None
    trace_robot = None
    traces = sorted(root.glob("trace_robot*.jsonl"))
    if traces:
        trace_path = traces[0]
        trace_robot = int(trace_path.stem[len("trace_robot"):])
        trace = []
        for n_line, line in enumerate(trace_path.read_text().splitlines(), start=1):
            try:
                trace.append(json.loads(line))
            except json.JSONDecodeError as err:
                raise RunFolderError(f"{trace_path}:{n_line}: not JSON: {err.msg}") from None

    return RunFolder(path=root, world=world, metrics=metrics, t=t, positions=positions,
                     headings=numbers["theta_rad"], commands=commands, modes=modes,
                     series=series, robots=robots, statuses=statuses, edges=edges,
                     obstacles=obstacles, estimates=estimates, trace=trace,
                     trace_robot=trace_robot)
