"""safeform.Scenario and safeform.simulate against the CLI's own runs and files."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import safeform

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"
CLI = os.environ.get("SAFEFORM_CLI", str(ROOT / "build" / "release" / "bin" / "safeform"))

# Every shipped scenario; the scale scenes (minutes each with lidar) for a few steps only, as the
# C++ suite does.
SHIPPED = [(p, None) for p in sorted(SCENARIOS.glob("*.yaml"))] + [
    (SCENARIOS / "scale" / "scale_n100.yaml", 20),
    (SCENARIOS / "scale" / "scale_n1000.yaml", 2),
]

# Wall-clock figures differ from run to run; everything else must not.
TIMING_KEYS = ("_time_ms",)


def without_timings(value):
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if not k.endswith(TIMING_KEYS)}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def run_cli(scenario: Path, out: Path, *options: str) -> dict:
    subprocess.run([CLI, "run", str(scenario), "--out", str(out), *options], check=True,
                   stdout=subprocess.DEVNULL)
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.parametrize("path,steps", SHIPPED, ids=lambda v: getattr(v, "name", str(v)))
def test_metrics_equal_those_of_safeform_run(path: Path, steps, tmp_path: Path):
    options = [] if steps is None else ["--steps", str(steps)]
    expected = run_cli(path, tmp_path / "cli", *options)
    result = safeform.simulate(safeform.Scenario.load(str(path)), steps=steps)
    assert without_timings(result.metrics) == without_timings(expected)
    assert set(result.metrics) == set(expected)


def test_arrays_equal_trajectory_csv(tmp_path: Path):
    path = SCENARIOS / "table1_o2_n8.yaml"
    run_cli(path, tmp_path / "cli", "--perception", "oracle")
    result = safeform.simulate(safeform.Scenario.load(str(path)), perception="oracle")
    rows = list(csv.DictReader((tmp_path / "cli" / "trajectory.csv").open()))
    instants, robots = result.positions.shape[:2]
    assert result.positions.shape == (instants, robots, 2)
    assert result.headings.shape == (instants, robots)
    assert result.commands.shape == (instants, robots, 2)
    assert len(rows) == instants * robots
    for index, row in enumerate(rows):
        k, i = divmod(index, robots)
        assert int(row["robot"]) == i
        assert float(row["t_s"]) == pytest.approx(result.t[k], abs=5e-4)
        # The file has six decimals.
        assert float(row["x_m"]) == pytest.approx(result.positions[k, i, 0], abs=5e-7)
        assert float(row["y_m"]) == pytest.approx(result.positions[k, i, 1], abs=5e-7)
        assert float(row["theta_rad"]) == pytest.approx(result.headings[k, i], abs=5e-7)
        assert float(row["ux_mps"]) == pytest.approx(result.commands[k, i, 0], abs=5e-7)
        assert float(row["uy_mps"]) == pytest.approx(result.commands[k, i, 1], abs=5e-7)
        assert row["mode"] == result.modes[k][i]


def test_options_are_those_of_safeform_run(tmp_path: Path):
    path = SCENARIOS / "table1_o2_n4.yaml"
    scenario = safeform.Scenario.load(str(path))
    expected = run_cli(path, tmp_path / "cli", "--controller", "distributed_cbf", "--seed", "7",
                       "--steps", "120", "--perception", "oracle")
    result = safeform.simulate(scenario, controller="distributed_cbf", seed=7, steps=120,
                               perception="oracle")
    assert without_timings(result.metrics) == without_timings(expected)
    assert result.metrics["controller"] == "distributed_cbf"
    assert len(result.t) <= 121
    # The scenario itself is left as it was.
    assert scenario.controller == "composed"
    assert scenario.steps != 120


def test_same_seed_same_run_on_any_thread_count():
    scenario = safeform.Scenario.load(str(SCENARIOS / "table1_o2_n20.yaml"))
    one = safeform.simulate(scenario, steps=150)
    two = safeform.simulate(scenario, steps=150, threads=2)
    np.testing.assert_array_equal(one.positions, two.positions)
    np.testing.assert_array_equal(one.commands, two.commands)
    assert one.modes == two.modes


def test_runs_in_python_threads_at_once_give_the_runs_alone():
    # simulate releases the GIL; two runs side by side must not disturb each other.
    scenario = safeform.Scenario.load(str(SCENARIOS / "narrow_passage.yaml"))
    alone = [safeform.simulate(scenario, seed=s, steps=200) for s in (1, 2)]
    together = [None, None]

    def run(k: int) -> None:
        together[k] = safeform.simulate(scenario, seed=k + 1, steps=200)

    threads = [threading.Thread(target=run, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, b in zip(alone, together):
        np.testing.assert_array_equal(a.positions, b.positions)


def test_scenario_properties():
    scenario = safeform.Scenario.load(str(SCENARIOS / "narrow_passage.yaml"))
    assert scenario.name == "narrow_passage"
    assert scenario.robots == 4
    assert scenario.dt_s == pytest.approx(0.1)
    assert scenario.perception in ("oracle", "lidar")
    assert scenario.formation_offsets_m.shape == (4, 2)
    assert all(0 <= a < 4 and 0 <= b < 4 for a, b in scenario.formation_edges)
    assert scenario.goal_m.shape == (2,)


def test_a_bad_file_names_its_file_line_and_field(tmp_path: Path):
    text = (SCENARIOS / "table1_o2_n4.yaml").read_text()
    bad = text.replace("dt_s: 0.1", "dt_s: -0.1", 1)
    assert bad != text
    path = tmp_path / "bad.yaml"
    path.write_text(bad)
    line = 1 + bad[: bad.index("dt_s: -0.1")].count("\n")
    with pytest.raises(safeform.ScenarioError) as caught:
        safeform.Scenario.load(str(path))
    assert str(caught.value).startswith(f"{path}:{line}: dt_s")
    assert isinstance(caught.value, safeform.Error)
    assert isinstance(caught.value, ValueError)


def test_missing_file_and_bad_text_raise_scenario_errors(tmp_path: Path):
    with pytest.raises(safeform.ScenarioError, match="no_such.yaml"):
        safeform.Scenario.load(str(tmp_path / "no_such.yaml"))
    with pytest.raises(safeform.ScenarioError, match=r"^mem\.yaml:1: "):
        safeform.Scenario.parse("name: x\n", "mem.yaml")
    with pytest.raises(safeform.ScenarioError):
        safeform.Scenario.parse("robots: [", "mem.yaml")


def test_bad_options_raise_errors_not_crashes():
    scenario = safeform.Scenario.load(str(SCENARIOS / "table1_o2_n4.yaml"))
    with pytest.raises(safeform.Error, match="perception"):
        safeform.simulate(scenario, perception="sonar")
    with pytest.raises(safeform.Error, match="unknown controller"):
        safeform.simulate(scenario, controller="orca")
    with pytest.raises(safeform.Error, match="steps"):
        safeform.simulate(scenario, steps=0)
    with pytest.raises(safeform.Error, match="seed"):
        safeform.simulate(scenario, seed=-1)
    with pytest.raises(safeform.Error, match="threads"):
        safeform.simulate(scenario, threads=-3)
