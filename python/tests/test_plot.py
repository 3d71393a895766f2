"""The run folder's series files against independent oracles, and `safeform plot`'s figures
against the run's own numbers, on every shipped scenario and on `safeform table1` output."""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import LineCollection

import safeform
from safeform import plot, run_folder
from safeform.run_folder import RunFolderError

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
CLI = os.environ.get("SAFEFORM_CLI", str(ROOT / "build" / "release" / "bin" / "safeform"))

# Every shipped scenario, 150 steps (the scale scenes: a few).
SHIPPED = [(p, 150) for p in sorted(SCENARIOS.glob("*.yaml"))] + [
    (SCENARIOS / "scale" / "scale_n100.yaml", 10),
    (SCENARIOS / "scale" / "scale_n1000.yaml", 2),
]


def cli(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run([CLI, *args], capture_output=True, text=True, check=check)


@pytest.fixture(scope="module")
def narrow(tmp_path_factory) -> run_folder.RunFolder:
    """narrow_passage in full (lidar, 1000 steps), robot 0 traced."""
    out = tmp_path_factory.mktemp("narrow") / "run"
    cli("run", str(SCENARIOS / "narrow_passage.yaml"), "--out", str(out), "--trace", "0")
    return run_folder.load(out)


def test_series_minima_are_the_metrics(narrow):
    m, s = narrow.metrics, narrow.series
    assert np.nanmin(s["min_robot_obstacle_distance_m"]) == m["min_robot_obstacle_distance_m"]
    assert np.nanmin(s["min_static_obstacle_distance_m"]) == m["min_static_obstacle_distance_m"]
    assert np.nanmin(s["min_robot_robot_distance_m"]) == m["min_robot_robot_distance_m"]
    assert np.mean(s["formation_error_m"]) == pytest.approx(m["avg_formation_error_m"], abs=1e-12)
    assert s["formation_error_m"][-1] == pytest.approx(m["final_formation_error_m"], abs=1e-15)
    assert s["contacts"].sum() == m["collisions"]
    assert s["fallbacks"][:-1].sum() == m["qp_fallbacks"]
    # The team's minimum at each instant is the least of the robots' own clearances (those to the
    # micrometre).
    np.testing.assert_allclose(s["min_robot_obstacle_distance_m"],
                               narrow.robots["obstacle_clearance_m"].min(axis=1), rtol=0,
                               atol=5e-7)
    # Time to goal: the first instant within the goal tolerance of the centre.
    reached = np.flatnonzero(s["goal_distance_m"] <= narrow.world["goal_tolerance_m"])
    assert narrow.t[reached[0]] == pytest.approx(m["time_to_goal_s"], abs=1e-9)


def test_clearances_and_distances_against_an_independent_computation(narrow):
    r = narrow.world["robot_radius_m"]
    for k in (0, 77, 150, 333, len(narrow.t) - 1):
        for i in range(narrow.robot_count):
            p = narrow.positions[k, i]
            nearest = min(safeform.geometry.signed_distance(outline[k], p)["distance_m"]
                          for outline in narrow.obstacles)
            # trajectory.csv's positions have 6 decimals
            assert narrow.robots["obstacle_clearance_m"][k, i] == pytest.approx(nearest - r,
                                                                                abs=2e-6)
            slot = np.array(narrow.world["slot_goals_m"][i])
            assert narrow.robots["slot_distance_m"][k, i] == pytest.approx(
                np.linalg.norm(p - slot), abs=2e-6)
        pairs = [np.linalg.norm(narrow.positions[k, i] - narrow.positions[k, j]) - 2 * r
                 for i in range(narrow.robot_count) for j in range(i)]
        assert narrow.series["min_robot_robot_distance_m"][k] == pytest.approx(min(pairs),
                                                                               abs=3e-6)
        for e, (i, j) in enumerate(narrow.world["formation_edges"]):
            offsets = np.array(narrow.world["formation_offsets_m"])
            assert narrow.edges["desired_m"][k, e] == pytest.approx(
                np.linalg.norm(offsets[i] - offsets[j]), abs=5e-7)
            assert narrow.edges["distance_m"][k, e] == pytest.approx(
                np.linalg.norm(narrow.positions[k, i] - narrow.positions[k, j]), abs=3e-6)
        error = np.abs(narrow.edges["distance_m"][k] - narrow.edges["desired_m"][k]).mean()
        assert narrow.series["formation_error_m"][k] == pytest.approx(error, abs=1e-6)


def test_tolerances_are_the_traced_controllers(narrow):
    # formation.csv's tolerance of robot 0's edges is the ε its trace reports each step.
    checked = 0
    for e, (i, j) in enumerate(narrow.world["formation_edges"]):
        if 0 not in (i, j):
            continue
        column = "tolerance_i_m" if i == 0 else "tolerance_j_m"
        other = j if i == 0 else i
        for k, step in enumerate(narrow.trace):
            values = dict(step["values"])
            assert narrow.edges[column][k, e] == pytest.approx(values[f"tolerance_{other}_m"],
                                                               abs=5e-7)
            checked += 1
    assert checked == 2 * len(narrow.trace)
    assert np.isnan(narrow.edges["tolerance_i_m"][-1]).all()  # the final state has no step
    # The run raised them: the elastic tube is in the figure's data, not a constant.
    assert np.nanmax(narrow.edges["tolerance_i_m"]) > np.nanmin(narrow.edges["tolerance_i_m"])


def test_moving_obstacles_follow_obstacles_csv(narrow):
    moving = [o for o, ob in enumerate(narrow.world["obstacles"]) if not ob["static"]]
    assert moving, "narrow_passage has movers"
    for o in moving:
        shift = narrow.obstacles[o] - narrow.obstacles[o][0]
        assert np.ptp(shift[:, :, 1]) > 0.05  # they move
        # a rigid translation: every vertex moves alike
        np.testing.assert_allclose(shift, shift[:, :1, :].repeat(shift.shape[1], axis=1),
                                   atol=1e-12)


def test_figures_are_written(narrow, tmp_path):
    written = plot.plot_run(narrow.path, tmp_path, formats=("png", "svg"))
    assert sorted(p.name for p in written) == sorted(
        f"{f}.{x}" for f in plot.FIGURES for x in ("png", "svg"))
    for p in written:
        head = p.read_bytes()[:64]
        assert head.startswith(b"\x89PNG") if p.suffix == ".png" else b"<?xml" in head


def artists(fig, gid):
    found = [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == gid]
    assert len(found) == 1, gid
    return found[0]


def test_the_trajectory_figure_plots_the_paths(narrow):
    fig = plot.trajectory_figure(narrow)
    for i in range(narrow.robot_count):
        segments = artists(fig, f"path robot {i}")
        assert isinstance(segments, LineCollection)
        got = np.array(segments.get_segments())
        np.testing.assert_array_equal(got[:, 0], narrow.positions[:-1, i])
        np.testing.assert_array_equal(got[:, 1], narrow.positions[1:, i])
        colours = segments.get_colors()
        # coloured by mode: the segments of two different modes differ in colour
        modes = [narrow.modes[k][i] for k in range(len(narrow.t) - 1)]
        first = {m: k for k, m in reversed(list(enumerate(modes)))}
        a, b = list(first.values())[:2]
        assert not np.array_equal(colours[a], colours[b])
    assert narrow.estimates is not None  # lidar: the estimates are drawn too
    k = plot.snapshot_instants(narrow)[1]
    j = int(np.flatnonzero(narrow.estimates.t <= narrow.t[k] + 1e-9)[-1])
    expected = [p for polys in narrow.estimates.outlines[j] for p in polys]
    drawn = artists(fig, "estimates").get_paths()
    assert len(drawn) >= len(expected) > 0
    starts = artists(fig, "starts")
    np.testing.assert_array_equal(starts.get_xydata(), narrow.positions[0])


def test_the_distance_figure_plots_the_run_numbers(narrow):
    fig = plot.distances_figure(narrow)
    for i in range(narrow.robot_count):
        line = artists(fig, f"clearance robot {i}")
        np.testing.assert_array_equal(line.get_xdata(), narrow.t)
        np.testing.assert_array_equal(line.get_ydata(), narrow.robots["obstacle_clearance_m"][:, i])
    np.testing.assert_array_equal(artists(fig, "min robot-robot").get_ydata(),
                                  narrow.series["min_robot_robot_distance_m"])
    np.testing.assert_array_equal(artists(fig, "formation error").get_ydata(),
                                  narrow.series["formation_error_m"])
    for e, (i, j) in enumerate(narrow.world["formation_edges"]):
        np.testing.assert_array_equal(
            artists(fig, f"edge error {i}-{j}").get_ydata(),
            np.abs(narrow.edges["distance_m"][:, e] - narrow.edges["desired_m"][:, e]))
        np.testing.assert_array_equal(artists(fig, f"edge tolerance {i}-{j}").get_ydata(),
                                      narrow.edges["tolerance_i_m"][:, e])
    params = narrow.world["controller_params"]
    levels = [line.get_ydata()[0] for ax in fig.axes[:1] for line in ax.get_lines()
              if line.get_linestyle() == "--"]
    assert levels == [params["obstacle_margin_m"]]


def test_the_timing_and_mode_figures_plot_the_run_numbers(narrow):
    fig = plot.timing_figure(narrow)
    for gid, column in (("avg solve", "avg_solve_time_ms"), ("max solve", "max_solve_time_ms"),
                        ("avg perception", "avg_perception_time_ms")):
        np.testing.assert_array_equal(artists(fig, gid).get_ydata(), narrow.series[column][:-1])
    # The mean over robots of robots.csv's times, at 6 decimals each.
    np.testing.assert_allclose(narrow.series["avg_solve_time_ms"][:-1],
                               narrow.robots["solve_time_ms"][:-1].mean(axis=1), atol=2e-6)
    fig = plot.modes_figure(narrow)
    index, names = plot.mode_timeline(narrow)
    shown = artists(fig, "mode timeline").get_array()
    np.testing.assert_array_equal(shown, index)
    for k in (0, 200, 999):
        assert [names[v] for v in shown[:, k]] == narrow.modes[k]


@pytest.mark.parametrize("path,steps", SHIPPED, ids=lambda v: getattr(v, "name", str(v)))
def test_plot_and_replay_work_on_every_shipped_scenario(path: Path, steps, tmp_path: Path):
    out = tmp_path / "run"
    cli("run", str(path), "--out", str(out), "--steps", str(steps))
    done = cli("plot", str(out), "--formats", "png")
    assert "wrote 4 figures" in done.stdout
    for name in plot.FIGURES:
        assert (out / f"{name}.png").stat().st_size > 1000
    assert "wrote" in cli("replay", str(out)).stdout
    assert (out / "replay.html").stat().st_size > 1000


def test_table1_plots(tmp_path: Path):
    # The five Table I files, 80 steps each.
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    for p in SCENARIOS.glob("table1_*.yaml"):
        text = re.sub(r"^steps: \d+$", "steps: 80", p.read_text(), flags=re.M)
        (scenes / p.name).write_text(text)
    out = tmp_path / "table1"
    done = cli("table1", "--scenarios", str(scenes), "--controllers", "composed,distributed_cbf",
               "--out", str(out), "--jobs", "2", "--plots")
    assert "wrote 45 figures" in done.stdout
    for scene in sorted(scenes.glob("*.yaml")):
        folder = out / scene.stem
        assert (folder / "comparison.png").exists()
        runs = {}
        for controller in ("composed", "distributed_cbf"):
            for name in plot.FIGURES:
                assert (folder / controller / f"{name}.png").exists()
            runs[controller] = run_folder.load(folder / controller)
            assert runs[controller].t[-1] == pytest.approx(8.0)
        fig = plot.comparison_figure(runs)
        for controller, run in runs.items():
            for column in ("min_robot_obstacle_distance_m", "min_robot_robot_distance_m",
                           "formation_error_m"):
                np.testing.assert_array_equal(
                    artists(fig, f"{column} {controller}").get_ydata(), run.series[column])
    assert "replay.html" in cli("replay", str(out / "table1_o2_n4" / "composed")).stdout


def test_bad_run_folders_are_named(narrow, tmp_path: Path):
    with pytest.raises(RunFolderError, match="not a folder"):
        run_folder.load(tmp_path / "nothing")
    broken = tmp_path / "broken"
    broken.mkdir()
    for f in narrow.path.iterdir():
        (broken / f.name).write_bytes(f.read_bytes())
    lines = (broken / "timeseries.csv").read_text().splitlines()
    lines[5] = lines[5].replace(",", ",x", 1)
    (broken / "timeseries.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(RunFolderError,
                       match=r"timeseries.csv:6: min_robot_obstacle_distance_m: 'x"):
        run_folder.load(broken)
    (broken / "timeseries.csv").write_text("t_s,other\n")
    with pytest.raises(RunFolderError, match=r"timeseries.csv:1: the header is not"):
        run_folder.load(broken)
    (broken / "world.json").unlink()
    with pytest.raises(RunFolderError, match=r"world.json: missing"):
        run_folder.load(broken)
    done = cli("plot", str(broken), check=False)
    assert done.returncode == 2 and "world.json: missing" in done.stderr
    done = cli("plot", str(narrow.path), "--formats", "gif", check=False)
    assert done.returncode == 2 and "'gif' is not one of" in done.stderr
    done = cli("replay", str(broken), check=False)
    assert done.returncode == 2 and "world.json: missing" in done.stderr
