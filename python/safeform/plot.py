"""The paper's figures from a run folder, with matplotlib (`safeform plot RUN_DIR`).

    python3 -m safeform.plot RUN_DIR [--out DIR] [--formats png,svg]
    python3 -m safeform.plot --table1 TABLE1_DIR [--formats png]

Each figure function returns the matplotlib Figure; the data it plots are the run folder's own
numbers (docs/python.md#figures).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection, PolyCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from . import run_folder  # noqa: E402
from .run_folder import RunFolder, RunFolderError  # noqa: E402

#: A colour per controller mode (trajectory.csv's mode); others are drawn grey.
MODE_COLOURS: Dict[str, str] = {
    "nominal": "#1f77b4",
    "slack": "#ff7f0e",
    "recovery": "#2ca02c",
    "safety": "#d62728",
    "connectivity_separation": "#9467bd",
    "separate_and_reach": "#8c564b",
    "stop": "#7f7f7f",
    "halted": "#e377c2",
    "distributed_cbf": "#17becf",
    "distributed_mpc": "#bcbd22",
    "elastic": "#2ca02c",
    "rigid": "#1f77b4",
}
OTHER_MODE = "#c7c7c7"

#: The figures `plot_run` writes, by file stem.
FIGURES = ("paths", "distances", "timing", "modes")


def _mode_colour(mode: str) -> str:
    return MODE_COLOURS.get(mode, OTHER_MODE)


def snapshot_instants(run: RunFolder, count: int = 4) -> List[int]:
    """The instants the trajectory figure draws obstacles and formations at: evenly spaced from
    the first to the last, `count` of them (fewer for a short run)."""
    last = len(run.t) - 1
    return sorted({round(last * s / (count - 1)) for s in range(count)})


def _estimate_index(run: RunFolder, k: int) -> Optional[int]:
    """The estimates.csv instant at or before instant k, if any."""
    if run.estimates is None or len(run.estimates.t) == 0:
        return None
    j = int(np.searchsorted(run.estimates.t, run.t[k] + 1e-9, side="right")) - 1
    return j if j >= 0 else None


def trajectory_figure(run: RunFolder) -> Figure:
    """After the paper's Fig. 3: obstacles (moving ones at the snapshot instants, fading; with
    lidar, what the robots estimated there, dashed), each robot's path coloured by its mode,
    formation snapshots, the goal and a 0.5 m scale bar."""
    fig, ax = plt.subplots(figsize=(8, 5.5))
    instants = snapshot_instants(run)
    fade = np.linspace(0.25, 0.9, len(instants))
    for o, outline in enumerate(run.obstacles):
        static = run.world["obstacles"][o]["static"]
        for alpha, k in zip(fade, instants if not static else [0]):
            ax.add_patch(PolygonPatch(outline[k], closed=True, facecolor="#888888",
                                      edgecolor="#444444", alpha=0.8 if static else alpha,
                                      linewidth=0.8, gid=f"obstacle {o} t={run.t[k]:.3f}"))
    if run.estimates is not None:
        estimated = []
        for k in instants:
            j = _estimate_index(run, k)
            if j is not None:
                estimated += [p for polys in run.estimates.outlines[j] for p in polys
                              if len(p) >= 2]
        ax.add_collection(PolyCollection(estimated, closed=True, facecolors="none",
                                         linestyles="--", edgecolors="#d62728", linewidths=0.6,
                                         alpha=0.6, gid="estimates"))
    used_modes: List[str] = []
    for i in range(run.robot_count):
        path = run.positions[:, i, :]
        segments = np.stack([path[:-1], path[1:]], axis=1)
        modes = [run.modes[k][i] for k in range(len(run.t) - 1)]
        colours = [_mode_colour(m) for m in modes]
        ax.add_collection(LineCollection(segments, colors=colours, linewidths=1.6,
                                         gid=f"path robot {i}"))
        used_modes += [m for m in dict.fromkeys(modes) if m not in used_modes]
    diameter = 2 * run.world["robot_radius_m"]
    pairs = np.array(run.world["formation_edges"], dtype=int).reshape(-1, 2)
    for alpha, k in zip(fade, instants):
        ax.add_collection(LineCollection(run.positions[k][pairs], colors="k", alpha=alpha,
                                         linewidths=0.7, gid=f"formation t={run.t[k]:.3f}"))
        ax.add_collection(EllipseCollection(diameter, diameter, 0.0, units="xy",
                                            offsets=run.positions[k],
                                            offset_transform=ax.transData, facecolors="none",
                                            edgecolors="k", alpha=alpha, linewidths=0.6,
                                            gid=f"robots t={run.t[k]:.3f}"))
    ax.plot(*run.positions[0].T, "o", color="#444444", markersize=3, linestyle="none",
            gid="starts")
    ax.plot(*run.world["goal_m"], "*", color="gold", markeredgecolor="k", markersize=15,
            label="goal")
    for mode in used_modes:
        ax.plot([], [], color=_mode_colour(mode), linewidth=2, label=mode)
    ax.set_aspect("equal")
    ax.autoscale_view()
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    bar_x, bar_y = x0 + 0.05 * (x1 - x0), y0 + 0.05 * (y1 - y0)
    ax.plot([bar_x, bar_x + 0.5], [bar_y, bar_y], "k-", linewidth=3, gid="scale bar")
    ax.text(bar_x + 0.25, bar_y + 0.02 * (y1 - y0), "0.5 m", ha="center", fontsize=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    stamps = ", ".join(f"{run.t[k]:.1f}" for k in instants)
    ax.set_title(f"{run.world['scenario']} / {run.world['controller']}  "
                 f"(snapshots at t = {stamps} s)")
    ax.legend(loc="best", fontsize=7)
    return fig


#: Teams and formations up to this size get a line (and a gid) per robot or edge in the distance
#: figure; larger ones one LineCollection each.
MAX_LINES = 40


def _curves(t: np.ndarray, values: np.ndarray) -> List[np.ndarray]:
    """One (T, 2) curve per row of `values` against `t`, for a LineCollection."""
    return [np.column_stack([t, v]) for v in values]


def thresholds(run: RunFolder) -> Dict[str, float]:
    """The distances the run's controller keeps, as clearances: 'robot_obstacle_m' (its obstacle
    margin) and 'robot_robot_m' (its centre-to-centre distance less two radii), where its
    parameters (world.json's controller_params) name them."""
    params = run.world.get("controller_params", {})
    out = {}
    if "obstacle_margin_m" in params:
        out["robot_obstacle_m"] = float(params["obstacle_margin_m"])
    for name in ("robot_distance_m", "pair_distance_m"):
        if name in params:
            out["robot_robot_m"] = float(params[name]) - 2 * run.world["robot_radius_m"]
    return out


def distances_figure(run: RunFolder) -> Figure:
    """After the paper's Fig. 4: (a) each robot's clearance to the nearest obstacle, (b) the
    closest robot pair's clearance, each with contact (0) and the controller's threshold, and
    (c) each formation edge's error |‖p_i − p_j‖ − d_ij| with its tolerance ε_ij(t), and the
    team's formation error."""
    fig, (a, b, c) = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    limits = thresholds(run)
    if run.robot_count <= MAX_LINES:
        for i in range(run.robot_count):
            a.plot(run.t, run.robots["obstacle_clearance_m"][:, i], linewidth=1,
                   label=f"robot {i}" if run.robot_count <= 10 else None,
                   gid=f"clearance robot {i}")
    else:
        a.add_collection(LineCollection(_curves(run.t, run.robots["obstacle_clearance_m"].T),
                                        linewidths=0.5, alpha=0.5, gid="clearance robots"))
        a.autoscale_view()
    b.plot(run.t, run.series["min_robot_robot_distance_m"], color="#1f77b4", linewidth=1,
           label="closest pair", gid="min robot-robot")
    for ax, key in ((a, "robot_obstacle_m"), (b, "robot_robot_m")):
        ax.axhline(0.0, color="#d62728", linewidth=1, label="contact")
        if key in limits:
            ax.axhline(limits[key], color="#d62728", linestyle="--", linewidth=1,
                       label=f"kept by the controller ({limits[key]:.3f} m)")
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    a.set_ylabel("robot–obstacle\nclearance [m]")
    b.set_ylabel("robot–robot\nclearance [m]")
    error = np.abs(run.edges["distance_m"] - run.edges["desired_m"])
    edges = run.world["formation_edges"]
    tolerance = run.edges["tolerance_i_m"]
    if len(edges) <= MAX_LINES:
        for e, (i, j) in enumerate(edges):
            line, = c.plot(run.t, error[:, e], linewidth=0.8, gid=f"edge error {i}-{j}",
                           label=f"|d_{i}{j} − d*|" if len(edges) <= 6 else None)
            if np.isfinite(tolerance[:, e]).any():
                c.plot(run.t, tolerance[:, e], "--", color=line.get_color(), linewidth=0.8,
                       gid=f"edge tolerance {i}-{j}")
    else:
        c.add_collection(LineCollection(_curves(run.t, error.T), linewidths=0.5, alpha=0.4,
                                        gid="edge errors"))
        c.add_collection(LineCollection(_curves(run.t, tolerance.T), linewidths=0.5,
                                        linestyles="--", alpha=0.4, gid="edge tolerances"))
        c.autoscale_view()
    c.plot(run.t, run.series["formation_error_m"], "k-", linewidth=1.5, label="formation error",
           gid="formation error")
    if np.isfinite(tolerance).any():
        c.plot([], [], "k--", linewidth=0.8, label="ε_ij(t)")
    c.set_ylabel("formation error [m]")
    c.set_xlabel("t [s]")
    c.legend(loc="upper right", fontsize=7, ncol=2)
    a.set_title(f"{run.world['scenario']} / {run.world['controller']}")
    return fig


def timing_figure(run: RunFolder) -> Figure:
    """Per-step controller solve time (mean and largest over the robots) and perception time."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    steps = slice(0, len(run.t) - 1)  # the final instant has no step
    ax.plot(run.t[steps], run.series["avg_solve_time_ms"][steps], linewidth=1,
            label="solve, mean over robots", gid="avg solve")
    ax.plot(run.t[steps], run.series["max_solve_time_ms"][steps], linewidth=0.8, alpha=0.7,
            label="solve, slowest robot", gid="max solve")
    ax.plot(run.t[steps], run.series["avg_perception_time_ms"][steps], linewidth=1,
            label="perception, mean over robots", gid="avg perception")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("wall time per robot [ms]")
    ax.set_title(f"{run.world['scenario']} / {run.world['controller']}: per-step time")
    ax.legend(loc="upper right", fontsize=7)
    return fig


def mode_timeline(run: RunFolder) -> tuple[np.ndarray, List[str]]:
    """The mode of each robot at each step as an index into the returned names, (N, T − 1)."""
    names: List[str] = []
    index = np.zeros((run.robot_count, len(run.t) - 1), dtype=int)
    for k in range(len(run.t) - 1):
        for i in range(run.robot_count):
            m = run.modes[k][i]
            if m not in names:
                names.append(m)
            index[i, k] = names.index(m)
    return index, names


def modes_figure(run: RunFolder) -> Figure:
    """A mode timeline per robot: one row per robot, coloured by the mode at each step."""
    index, names = mode_timeline(run)
    fig, ax = plt.subplots(figsize=(8, 0.8 + 0.25 * run.robot_count))
    colours = matplotlib.colors.ListedColormap([_mode_colour(m) for m in names])
    dt = run.world["dt_s"]
    ax.imshow(index, aspect="auto", interpolation="nearest", cmap=colours,
              vmin=-0.5, vmax=len(names) - 0.5, extent=(0, dt * index.shape[1],
                                                        run.robot_count - 0.5, -0.5),
              gid="mode timeline")
    for m in names:
        ax.plot([], [], color=_mode_colour(m), linewidth=6, label=m)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("robot")
    ax.set_title(f"{run.world['scenario']} / {run.world['controller']}: modes")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
    return fig


def _save(fig: Figure, stem: Path, formats: Sequence[str]) -> List[Path]:
    """Writes `fig` as stem.<format> for each format, closes it, and returns the files."""
    files = [stem.with_name(f"{stem.name}.{fmt}") for fmt in formats]
    for file in files:
        fig.savefig(file, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return files


def plot_run(path: str | Path, out: Optional[str | Path] = None,
             formats: Sequence[str] = ("png", "svg")) -> List[Path]:
    """Writes the run folder's figures (FIGURES, one file per format each) to `out` (default: the
    run folder) and returns their paths."""
    run = run_folder.load(path)
    target = Path(out) if out is not None else run.path
    target.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in (("paths", trajectory_figure), ("distances", distances_figure),
                       ("timing", timing_figure), ("modes", modes_figure)):
        written += _save(make(run), target / name, formats)
    return written


def comparison_figure(runs: Dict[str, RunFolder]) -> Figure:
    """One Table I scenario's controllers side by side: the closest robot–obstacle and robot–robot
    clearances and the formation error over time, one curve per controller."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    columns = (("min_robot_obstacle_distance_m", "min robot–obstacle\nclearance [m]"),
               ("min_robot_robot_distance_m", "min robot–robot\nclearance [m]"),
               ("formation_error_m", "formation error [m]"))
    for controller, run in runs.items():
        for ax, (column, _) in zip(axes, columns):
            ax.plot(run.t, run.series[column], linewidth=1, label=controller,
                    gid=f"{column} {controller}")
    for ax, (_, label) in zip(axes, columns):
        ax.set_ylabel(label)
    for ax in axes[:2]:
        ax.axhline(0.0, color="#d62728", linewidth=1)
    axes[0].legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("t [s]")
    scenario = next(iter(runs.values())).world["scenario"]
    axes[0].set_title(f"{scenario}: the controllers compared")
    return fig


def plot_table1(path: str | Path, formats: Sequence[str] = ("png",)) -> List[Path]:
    """Every run of a `safeform table1` folder (DIR/<scenario>/<controller>/) gets its figures,
    and every scenario one comparison figure, DIR/<scenario>/comparison.<format>."""
    root = Path(path)
    scenarios = sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
    if not scenarios:
        raise RunFolderError(f"{root}: no scenario folders (the --out folder of safeform table1)")
    written = []
    for scenario in scenarios:
        runs = {}
        for run_dir in sorted(p for p in scenario.iterdir() if p.is_dir()):
            written += plot_run(run_dir, formats=formats)
            runs[run_dir.name] = run_folder.load(run_dir)
        if runs:
            written += _save(comparison_figure(runs), scenario / "comparison", formats)
    return written


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="safeform plot",
                                     description="The paper's figures from a run folder")
    parser.add_argument("run_dir", help="run folder (safeform run --out), or with --table1 the "
                        "folder of safeform table1")
    parser.add_argument("--out", help="folder for the figures (default: the run folder)")
    parser.add_argument("--formats", default=None,
                        help="comma-separated file formats (default png,svg; png with --table1)")
    parser.add_argument("--table1", action="store_true",
                        help="run_dir is a safeform table1 folder: every run and a comparison "
                        "per scenario")
    args = parser.parse_args(argv)
    formats = [f for f in (args.formats or ("png" if args.table1 else "png,svg")).split(",") if f]
    supported = plt.gcf().canvas.get_supported_filetypes()
    plt.close("all")
    for f in formats:
        if f not in supported:
            print(f"safeform plot: error: --formats: '{f}' is not one of "
                  f"{', '.join(sorted(supported))}", file=sys.stderr)
            return 2
    try:
        if args.table1:
            if args.out:
                print("safeform plot: error: --out does not apply with --table1 (the figures go "
                      "beside each run)", file=sys.stderr)
                return 2
            written = plot_table1(args.run_dir, formats)
        else:
            written = plot_run(args.run_dir, args.out, formats)
    except RunFolderError as e:
        print(f"safeform plot: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {len(written)} figures: {', '.join(str(p) for p in written[:8])}"
          + (" …" if len(written) > 8 else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
