"""examples/python/ runs as its headers say, and writes what it says it writes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import safeform

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"


def run(example: str, *args: str, cwd: Path) -> str:
    # The package this suite imports, wherever the example runs from.
    env = dict(os.environ, PYTHONPATH=str(Path(safeform.__file__).resolve().parents[1]))
    done = subprocess.run([sys.executable, str(EXAMPLES / example), *args], cwd=cwd, env=env,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_run_and_plot_writes_its_figure(tmp_path: Path):
    figure = tmp_path / "paths.png"
    out = run("01_run_and_plot.py", str(figure), cwd=tmp_path)
    assert "narrow_passage: 4 robots" in out
    assert "collisions 0" in out
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_custom_loop_reaches_the_goal_clear_of_the_block(tmp_path: Path):
    out = run("02_custom_loop.py", cwd=tmp_path)
    closest = float(out.split("closest approach to the block's surface ")[1].split(" m")[0])
    assert closest > 0.05  # the robot's radius: it never touched the block
    steps = int(out.split("after ")[1].split(" steps")[0])
    assert steps < 400  # it stopped at the goal, not at the step limit


def test_robotarium_certificate_gets_every_robot_to_its_goal_apart(tmp_path: Path):
    out = run("03_robotarium_certificate.py", cwd=tmp_path)
    assert "8 robots at their goals" in out
    steps = int(out.split("after ")[1].split(" steps")[0])
    assert steps < 3000  # it stopped because every robot arrived, not at the step limit
    closest = float(out.split("closest centres ")[1].split(" m")[0])
    assert closest >= 0.17 - 1e-3
    unfiltered = float(out.split("without the certificate: ")[1].split("closest centres ")[1]
                       .split(" m")[0])
    assert unfiltered < 0.17  # the same script collides without it: the certificate did work
