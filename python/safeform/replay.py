"""A run played back in the browser (`safeform replay RUN_DIR`): one self-contained replay.html,
its data and script inline, that works offline from the file system.

    python3 -m safeform.replay RUN_DIR [--out FILE]

The page draws the robots (footprints, headings, modes by colour), the formation edges, the true
obstacles and what the picked robot estimated (lidar), with a time slider, play/pause, a speed
choice and a robot picker that lists the picked robot's QP rows where the run has its trace
(`safeform run --trace I`). Each robot is an SVG circle whose cx, cy are its position in metres
(the scene's y axis points up), so a test reads positions back from the page.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

from . import run_folder
from .run_folder import RunFolder, RunFolderError


def _finite(v: float) -> Optional[float]:
    return None if not math.isfinite(v) else round(float(v), 6)


def replay_data(run: RunFolder) -> Dict[str, Any]:
    """What the page embeds: the world, and per instant the positions, headings, modes, moving
    obstacles' outlines, the recorded estimates and the trace's rows."""
    modes: List[str] = []
    mode_index = []
    for k in range(len(run.t)):
        row = []
        for m in run.modes[k]:
            if m not in modes:
                modes.append(m)
            row.append(modes.index(m))
        mode_index.append(row)
    moving = [o for o, ob in enumerate(run.world["obstacles"]) if not ob["static"]]
    data: Dict[str, Any] = {
        "world": run.world,
        "metrics": run.metrics,
        "t": [round(float(t), 6) for t in run.t],
        # positions[k][i] = [x, y] [m]: as trajectory.csv gives them
        "positions": [[[float(p[0]), float(p[1])] for p in row] for row in run.positions],
        "headings": [[round(float(h), 6) for h in row] for row in run.headings],
        "modes": modes,
        "mode_index": mode_index,
        "statuses": run.statuses,
        "moving_obstacles": moving,
        # moving_outlines[k][m] = outline of obstacle moving[m] at instant k
        "moving_outlines": [[[[round(float(v), 6) for v in p] for p in run.obstacles[o][k]]
                             for o in moving] for k in range(len(run.t))],
        "estimates": None,
        "trace": None,
        "trace_robot": run.trace_robot,
    }
    if run.estimates is not None:
        data["estimates"] = {
            "t": [float(t) for t in run.estimates.t],
            "outlines": [[[[[round(float(v), 6) for v in p] for p in poly] for poly in robot]
                          for robot in k] for k in run.estimates.outlines],
        }
    if run.trace is not None:
        data["trace"] = [{"t_s": s["t_s"], "mode": s["mode"], "status": s["status"],
                          "rows": [[r["row"], _finite(r["h"]) if r["h"] is not None else None,
                                    r["gate"], r["multiplier"], r["active"]]
                                   for r in s["rows"]]}
                         for s in run.trace]
    return data


# The page: styles, markup and script. __DATA__ is replaced by the run's JSON.
PAGE = r"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>safeform replay: __TITLE__</title>
<style>
  body { font-family: system-ui, sans-serif; margin: 0; display: flex; height: 100vh; }
  #main { flex: 1; display: flex; flex-direction: column; min-width: 0; }
  #scene { flex: 1; background: #fafafa; border-bottom: 1px solid #ccc; }
  #controls { padding: 6px 10px; display: flex; gap: 10px; align-items: center; flex-wrap: wrap; }
  #time { flex: 1; min-width: 200px; }
  #side { width: 340px; overflow: auto; border-left: 1px solid #ccc; padding: 8px;
          font-size: 12px; }
  table { border-collapse: collapse; width: 100%; }
  td, th { border-bottom: 1px solid #eee; padding: 1px 4px; text-align: left; }
  tr.active td { background: #ffe9c7; }
  .legend span { display: inline-block; width: 10px; height: 10px; margin-right: 4px; }
  .obstacle { fill: #999; fill-opacity: 0.75; stroke: #444; }
  .estimate { fill: none; stroke: #d62728; stroke-dasharray: 0.02 0.015; }
  .edge { stroke: #333; stroke-opacity: 0.6; }
  .path { fill: none; stroke-opacity: 0.35; }
  .heading { stroke: #000; }
  .robot { stroke: #000; fill-opacity: 0.85; }
  .robot.picked { stroke: #d62728; }
</style>
</head>
<body>
<div id="main">
  <svg id="scene" xmlns="http://www.w3.org/2000/svg" preserveAspectRatio="xMidYMid meet">
    <g id="world" transform="scale(1,-1)">
      <g id="obstacles"></g><g id="estimates"></g><g id="paths"></g><g id="edges"></g>
      <g id="goal"></g><g id="robots"></g>
    </g>
  </svg>
  <div id="controls">
    <button id="play" type="button">play</button>
    <label>speed <select id="speed">
      <option value="0.25">0.25×</option><option value="0.5">0.5×</option>
      <option value="1" selected>1×</option><option value="2">2×</option>
      <option value="4">4×</option><option value="10">10×</option>
    </select></label>
    <input id="time" type="range" min="0" step="1" value="0" aria-label="time">
    <span id="time-label"></span>
    <label>robot <select id="robot"></select></label>
  </div>
</div>
<div id="side">
  <h3 id="title"></h3>
  <div id="summary"></div>
  <div class="legend" id="legend"></div>
  <h4>picked robot</h4>
  <div id="picked"></div>
  <div id="rows"></div>
</div>
<script id="replay-data" type="application/json">__DATA__</script>
<script>
"use strict";
const data = JSON.parse(document.getElementById("replay-data").textContent);
const world = data.world;
const SVG = "http://www.w3.org/2000/svg";
const PALETTE = {nominal: "#1f77b4", slack: "#ff7f0e", recovery: "#2ca02c", safety: "#d62728",
  connectivity_separation: "#9467bd", separate_and_reach: "#8c564b", stop: "#7f7f7f",
  halted: "#e377c2", distributed_cbf: "#17becf", distributed_mpc: "#bcbd22", elastic: "#2ca02c",
  rigid: "#1f77b4", final: "#ffffff"};
const colour = (mode) => PALETTE[mode] || "#c7c7c7";
const count = world.formation_offsets_m.length;
const radius = world.robot_radius_m;

function make(tag, attrs, parent) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  parent.appendChild(e);
  return e;
}
const points = (outline) => outline.map((p) => p[0] + "," + p[1]).join(" ");

// The view: every position, obstacle and goal, with a margin.
let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
const extend = (p) => {
  x0 = Math.min(x0, p[0]); x1 = Math.max(x1, p[0]);
  y0 = Math.min(y0, p[1]); y1 = Math.max(y1, p[1]);
};
for (const row of data.positions) row.forEach(extend);
for (const o of world.obstacles) o.vertices_m.forEach(extend);
for (const row of data.moving_outlines) for (const o of row) o.forEach(extend);
extend(world.goal_m);
const pad = 0.2;
x0 -= pad; x1 += pad; y0 -= pad; y1 += pad;
const scene = document.getElementById("scene");
scene.setAttribute("viewBox", [x0, -y1, x1 - x0, y1 - y0].join(" "));
const stroke = 0.004 * Math.max(x1 - x0, y1 - y0);
document.getElementById("world").setAttribute("stroke-width", stroke);

const obstacleLayer = document.getElementById("obstacles");
const outlines = world.obstacles.map((o, index) =>
  make("polygon", {class: "obstacle", "data-obstacle": index, points: points(o.vertices_m)},
       obstacleLayer));
const paths = document.getElementById("paths");
for (let i = 0; i < count; ++i) {
  make("polyline", {class: "path", stroke: "#555", points: points(data.positions.map((r) => r[i]))},
       paths);
}
const edgeLayer = document.getElementById("edges");
const edges = world.formation_edges.map(([a, b]) =>
  make("line", {class: "edge", "data-edge": a + "-" + b}, edgeLayer));
const goal = document.getElementById("goal");
make("circle", {cx: world.goal_m[0], cy: world.goal_m[1], r: world.goal_tolerance_m,
                fill: "gold", stroke: "#000"}, goal);
for (const s of world.slot_goals_m) {
  make("circle", {cx: s[0], cy: s[1], r: radius * 0.4, fill: "none", stroke: "#999"}, goal);
}
const robotLayer = document.getElementById("robots");
const robots = [], headings = [];
for (let i = 0; i < count; ++i) {
  robots.push(make("circle", {class: "robot", "data-robot": i, r: radius}, robotLayer));
  headings.push(make("line", {class: "heading"}, robotLayer));
}
const estimateLayer = document.getElementById("estimates");

const slider = document.getElementById("time");
slider.max = data.t.length - 1;
const picker = document.getElementById("robot");
for (let i = 0; i < count; ++i) {
  const option = document.createElement("option");
  option.value = i;
  option.textContent = "robot " + i + (i === data.trace_robot ? " (traced)" : "");
  picker.appendChild(option);
}
if (data.trace_robot !== null) picker.value = data.trace_robot;

document.getElementById("title").textContent = world.scenario + " / " + world.controller;
const m = data.metrics;
const fixed = (v, d) => (v === null || v === undefined ? "–" : Number(v).toFixed(d));
document.getElementById("summary").innerHTML =
  count + " robots, " + world.obstacles.length + " obstacles, " + world.perception +
  " perception<br>time to goal " + fixed(m.time_to_goal_s, 1) + " s, collisions " +
  m.collisions + ", min d_ro " + fixed(m.min_robot_obstacle_distance_m, 3) + " m, min d_rr " +
  fixed(m.min_robot_robot_distance_m, 3) + " m";
document.getElementById("legend").innerHTML = data.modes.filter((n) => n !== "final")
  .map((n) => '<div><span style="background:' + colour(n) + '"></span>' + n + "</div>").join("");

function estimateIndex(t) {
  const e = data.estimates;
  if (!e) return -1;
  let lo = -1;
  for (let j = 0; j < e.t.length && e.t[j] <= t + 1e-9; ++j) lo = j;
  return lo;
}

let instant = 0;
function show(k) {
  instant = Math.max(0, Math.min(data.t.length - 1, k));
  slider.value = instant;
  const at = data.positions[instant];
  for (let i = 0; i < count; ++i) {
    const [x, y] = at[i];
    const h = data.headings[instant][i];
    robots[i].setAttribute("cx", x);
    robots[i].setAttribute("cy", y);
    robots[i].setAttribute("fill", colour(data.modes[data.mode_index[instant][i]]));
    robots[i].classList.toggle("picked", i === Number(picker.value));
    headings[i].setAttribute("x1", x);
    headings[i].setAttribute("y1", y);
    headings[i].setAttribute("x2", x + 1.4 * radius * Math.cos(h));
    headings[i].setAttribute("y2", y + 1.4 * radius * Math.sin(h));
  }
  world.formation_edges.forEach(([a, b], e) => {
    edges[e].setAttribute("x1", at[a][0]); edges[e].setAttribute("y1", at[a][1]);
    edges[e].setAttribute("x2", at[b][0]); edges[e].setAttribute("y2", at[b][1]);
  });
  data.moving_obstacles.forEach((o, j) => {
    outlines[o].setAttribute("points", points(data.moving_outlines[instant][j]));
  });
  const picked = Number(picker.value);
  estimateLayer.replaceChildren();
  const j = estimateIndex(data.t[instant]);
  if (j >= 0) {
    for (const poly of data.estimates.outlines[j][picked]) {
      make("polygon", {class: "estimate", points: points(poly)}, estimateLayer);
    }
  }
  document.getElementById("time-label").textContent =
    "t = " + data.t[instant].toFixed(1) + " s (step " + instant + " of " + (data.t.length - 1) +
    ")";
  const mode = data.modes[data.mode_index[instant][picked]];
  document.getElementById("picked").innerHTML =
    "robot " + picked + ": (" + at[picked][0].toFixed(3) + ", " + at[picked][1].toFixed(3) +
    ") m, mode " + mode + ", status " + (data.statuses[instant][picked] || "–") +
    (j >= 0 ? ", estimates of t = " + data.estimates.t[j].toFixed(1) + " s" : "");
  const rows = document.getElementById("rows");
  if (data.trace && picked === data.trace_robot && instant < data.trace.length) {
    const step = data.trace[instant];
    rows.innerHTML = "<table><tr><th>QP row</th><th>h</th><th>gate</th><th>multiplier</th></tr>" +
      step.rows.map((r) => "<tr" + (r[4] ? ' class="active"' : "") + "><td>" + r[0] +
        "</td><td>" + fixed(r[1], 4) + "</td><td>" + fixed(r[2], 3) + "</td><td>" +
        fixed(r[3], 4) + "</td></tr>").join("") + "</table>";
  } else {
    rows.textContent = data.trace ? "QP rows: only robot " + data.trace_robot + " was traced"
                                  : "QP rows: run with --trace I to see them here";
  }
}

let playing = false, last = null, carry = 0;
const play = document.getElementById("play");
function frame(now) {
  if (!playing) return;
  if (last !== null) {
    carry += (now - last) / 1000 * Number(document.getElementById("speed").value) / world.dt_s;
    const steps = Math.floor(carry);
    carry -= steps;
    if (steps > 0) show(instant + steps);
    if (instant >= data.t.length - 1) { toggle(); return; }
  }
  last = now;
  requestAnimationFrame(frame);
}
function toggle() {
  playing = !playing;
  play.textContent = playing ? "pause" : "play";
  last = null; carry = 0;
  if (playing) {
    if (instant >= data.t.length - 1) show(0);
    requestAnimationFrame(frame);
  }
}
play.addEventListener("click", toggle);
slider.addEventListener("input", () => show(Number(slider.value)));
picker.addEventListener("change", () => show(instant));
document.addEventListener("keydown", (e) => {
  // The slider and the choosers handle their own keys.
  if (e.target === slider || e.target.tagName === "SELECT") return;
  if (e.key === " ") { e.preventDefault(); toggle(); }
  if (e.key === "ArrowRight") show(instant + 1);
  if (e.key === "ArrowLeft") show(instant - 1);
});
show(0);
</script>
</body>
</html>
"""


def replay_html(run: RunFolder) -> str:
    """The replay page of `run`, self-contained."""
    text = json.dumps(replay_data(run), separators=(",", ":"), allow_nan=False)
    # Inside a <script> element, "</" could close it: JSON may write "<" as \u003c instead.
    text = text.replace("<", "\\u003c")
    title = f"{run.world['scenario']} / {run.world['controller']}"
    title = title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return PAGE.replace("__TITLE__", title).replace("__DATA__", text)


def write_replay(path: str | Path, out: Optional[str | Path] = None) -> Path:
    """Writes the replay page of the run folder at `path` to `out` (default RUN_DIR/replay.html)
    and returns its path."""
    run = run_folder.load(path)
    target = Path(out) if out is not None else run.path / "replay.html"
    target.write_text(replay_html(run))
    return target


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="safeform replay",
                                     description="A run played back in the browser")
    parser.add_argument("run_dir", help="run folder (safeform run --out, or a table1 run)")
    parser.add_argument("--out", help="page to write (default RUN_DIR/replay.html)")
    args = parser.parse_args(argv)
    try:
        written = write_replay(args.run_dir, args.out)
    except RunFolderError as e:
        print(f"safeform replay: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"safeform replay: error: {args.out}: cannot write: {e.strerror}", file=sys.stderr)
        return 2
    print(f"wrote {written}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
