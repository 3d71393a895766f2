"""Run a shipped scenario from Python and plot the robots' paths.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/01_run_and_plot.py [OUT.png]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402

import safeform  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("narrow_passage_paths.png")

scenario = safeform.Scenario.load(str(ROOT / "scenarios" / "narrow_passage.yaml"))
result = safeform.simulate(scenario, perception="oracle")
m = result.metrics
print(f"{scenario.name}: {scenario.robots} robots, stop {result.stop_reason}, "
      f"collisions {m['collisions']}, min robot-obstacle distance {m['min_robot_obstacle_distance_m']:.3f} m")

fig, ax = plt.subplots(figsize=(7, 4))
for i in range(scenario.robots):
    path = result.positions[:, i, :]
    ax.plot(path[:, 0], path[:, 1], label=f"robot {i}")
    ax.plot(*path[0], "o", color="grey")
ax.plot(*scenario.goal_m, "k*", markersize=12, label="goal")
ax.set_aspect("equal")
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.legend(loc="best", fontsize=8)
fig.savefig(out, dpi=120, bbox_inches="tight")
print(f"wrote {out}")
