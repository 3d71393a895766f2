"""`safeform replay`'s page in headless Chromium (selenium) and headless Firefox (Marionette): it
loads from the file system with no console errors, and moving the slider puts every robot where
trajectory.csv says."""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from safeform import replay, run_folder

ROOT = Path(__file__).resolve().parents[2]
CLI = os.environ.get("SAFEFORM_CLI", str(ROOT / "build" / "release" / "bin" / "safeform"))
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
FIREFOX = shutil.which("firefox-esr") or "/usr/bin/firefox-esr"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """narrow_passage, 300 steps, lidar, robot 1 traced, with its replay page."""
    out = tmp_path_factory.mktemp("replay") / "run"
    subprocess.run([CLI, "run", str(ROOT / "scenarios" / "narrow_passage.yaml"), "--out",
                    str(out), "--steps", "300", "--trace", "1"], check=True,
                   stdout=subprocess.DEVNULL)
    done = subprocess.run([CLI, "replay", str(out)], check=True, capture_output=True, text=True)
    assert f"wrote {out / 'replay.html'}" in done.stdout
    return out


@pytest.fixture(scope="module")
def browser():
    # A missing browser fails the suite: scripts/install-deps installs chromium, chromium-driver
    # and python3-selenium.
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    assert Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists(), \
        "headless Chromium is missing: run scripts/install-deps"
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--allow-file-access-from-files"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    yield driver
    driver.quit()


def trajectory(path: Path) -> dict:
    """trajectory.csv's positions by (instant, robot)."""
    rows = {}
    with (path / "trajectory.csv").open() as f:
        for row in csv.DictReader(f):
            rows.setdefault(row["t_s"], []).append((float(row["x_m"]), float(row["y_m"])))
    return rows


def drawn_positions(driver) -> list:
    return driver.execute_script(
        "return [...document.querySelectorAll('circle.robot')]"
        ".map(c => [Number(c.getAttribute('data-robot')), Number(c.getAttribute('cx')),"
        " Number(c.getAttribute('cy'))]);")


def test_the_page_is_self_contained(run_dir: Path):
    page = (run_dir / "replay.html").read_text()
    assert "<script src" not in page and "<link" not in page and "@import" not in page
    assert "https://" not in page
    # the only URL is the SVG namespace, which is a name, never fetched
    assert page.count("http://") == page.count("http://www.w3.org/2000/svg")


def test_the_slider_puts_every_robot_where_trajectory_csv_says(run_dir: Path, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    browser.get((run_dir / "replay.html").as_uri())
    assert browser.title == "safeform replay: narrow_passage / composed"
    rows = trajectory(run_dir)
    times = list(rows)
    slider = browser.find_element(By.ID, "time")
    assert int(slider.get_attribute("max")) == len(times) - 1

    def check(k: int):
        drawn = sorted(drawn_positions(browser))
        assert [d[0] for d in drawn] == list(range(4))
        for (i, x, y), (x_csv, y_csv) in zip(drawn, rows[times[k]]):
            assert x == pytest.approx(x_csv, abs=1e-12), (k, i)
            assert y == pytest.approx(y_csv, abs=1e-12), (k, i)
        label = browser.find_element(By.ID, "time-label").text
        assert label.startswith(f"t = {float(times[k]):.1f} s (step {k} of")

    check(0)
    # Moved as a user moves it: keys on the focused slider...
    slider.send_keys(Keys.ARROW_RIGHT)
    slider.send_keys(Keys.ARROW_RIGHT)
    check(2)
    slider.send_keys(Keys.END)
    check(len(times) - 1)
    # ... and dragged to a value (the input event a drag fires).
    for k in (137, 1, 250, 0):
        browser.execute_script(
            "const s = document.getElementById('time'); s.value = arguments[0];"
            "s.dispatchEvent(new Event('input'));", k)
        check(k)
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []


def test_play_advances_and_the_picker_shows_the_traced_rows(run_dir: Path, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    browser.get((run_dir / "replay.html").as_uri())
    Select(browser.find_element(By.ID, "speed")).select_by_value("10")
    play = browser.find_element(By.ID, "play")
    play.click()
    assert play.text == "pause"
    time.sleep(1.0)
    play.click()
    assert play.text == "play"
    k = int(browser.find_element(By.ID, "time").get_attribute("value"))
    assert k > 10  # 10× real time: about 100 steps of 0.1 s in a second
    rows = trajectory(run_dir)
    drawn = sorted(drawn_positions(browser))
    assert [(x, y) for _, x, y in drawn] == pytest.approx(rows[list(rows)[k]], abs=1e-12)

    run = run_folder.load(run_dir)
    picker = Select(browser.find_element(By.ID, "robot"))
    assert picker.first_selected_option.text == "robot 1 (traced)"
    table = browser.find_elements(By.CSS_SELECTOR, "#rows tr")
    step = run.trace[k]
    assert len(table) == 1 + len(step["rows"])
    assert [r.text.split(" ")[0] for r in table[1:4]] == [r["row"].split(" ")[0]
                                                          for r in step["rows"][:3]]
    active = browser.find_elements(By.CSS_SELECTOR, "#rows tr.active")
    assert len(active) == sum(r["active"] for r in step["rows"])
    picker.select_by_value("2")
    assert "only robot 1 was traced" in browser.find_element(By.ID, "rows").text
    assert "robot 2:" in browser.find_element(By.ID, "picked").text
    # What robot 2 estimated at the last estimates instant at or before now.
    estimates = run.estimates
    j = max(n for n, t in enumerate(estimates.t) if t <= run.t[k] + 1e-9)
    drawn_estimates = browser.find_elements(By.CSS_SELECTOR, "#estimates polygon")
    assert len(drawn_estimates) == len(estimates.outlines[j][2])
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []


def test_firefox_draws_the_same_positions(run_dir: Path):
    # Marionette, Firefox's own protocol (python/tests/marionette.py), on a loopback port of its
    # own profile; a missing Firefox fails the suite as a missing Chromium does.
    from marionette import Firefox

    assert Path(FIREFOX).exists(), "Firefox is missing: run scripts/install-deps"
    browser = Firefox(FIREFOX, port=28281)
    try:
        browser.get((run_dir / "replay.html").as_uri())
        assert browser.command("WebDriver:GetTitle", {})["value"] == \
            "safeform replay: narrow_passage / composed"
        rows = trajectory(run_dir)
        times = list(rows)
        for k in (0, 3, 137, len(times) - 1):
            drawn = browser.execute(
                "const s = document.getElementById('time'); s.value = arguments[0];"
                "s.dispatchEvent(new Event('input'));"
                "return [...document.querySelectorAll('circle.robot')]"
                ".map(c => [Number(c.getAttribute('cx')), Number(c.getAttribute('cy'))]);", k)
            assert [tuple(p) for p in drawn] == pytest.approx(rows[times[k]], abs=1e-12), k
        # The traced robot's QP rows at step 137: one table row per QP row, and its header.
        listed = browser.execute(
            "const s = document.getElementById('time'); s.value = 137;"
            "s.dispatchEvent(new Event('input'));"
            "return document.querySelectorAll('#rows tr').length;")
        assert listed == 1 + len(run_folder.load(run_dir).trace[137]["rows"])
    finally:
        browser.close()


def test_an_escaped_page(tmp_path: Path, run_dir: Path):
    # A mode or row name with markup in it stays data: the embedded JSON never closes its script.
    run = run_folder.load(run_dir)
    run.world["scenario"] = "</script><b>x</b>"
    page = replay.replay_html(run)
    data = page.split('<script id="replay-data" type="application/json">')[1]
    assert "</script>" not in data.split("</script>\n<script>")[0]
    assert "&lt;/script&gt;" in page.split("<title>")[1].split("</title>")[0]
