"""The command line for maneuvers of several segments (issue 11 items 5, 6): ``ffplan plan`` with [maneuver]
max_segments, ``ffplan maneuver-map`` and the figures, end to end in temporary folders."""
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import ffplan
from conftest import DEG, _cli_env

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MANEUVER_FIGS = ["fig2_motion.png", "fig3_angles.png", "fig4_rates.png", "fig5_tau2_forearm.png",
                 "fig6_tau1_upper_arm.png", "joint_angles.png"]

TOML = """\
[params]
m = [40.0, 4.0, 3.0]
I = [1.667, 0.333, 0.250]
l = [0.5, 0.5, 0.5]
r = [0.0, 0.5, 0.5]
[start]
theta_deg = [10.0, 40.0, 45.0]
[goal]
theta_deg = [60.0, 90.0, 95.0]
[maneuver]
max_segments = 4
[limits]
q1_range_deg = [-170.0, 170.0]
q2_range_deg = [-170.0, 170.0]
"""


def run(args, cwd, timeout=300):
    """`python -m ffplan ...` as a user runs it (the package on PYTHONPATH when the caller set one)."""
    env = _cli_env()
    if os.environ.get("PYTHONPATH"):
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    return subprocess.run([sys.executable, "-m", "ffplan", *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


def clean_failure(res, code, *needles):
    assert res.returncode == code, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr + res.stdout
    lines = [ln for ln in res.stderr.strip().splitlines() if ln and not ln.startswith(("usage:", " "))]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, path
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def wrapped_deg(x):
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


def single_quartic_reaches(p, theta_in, goal, wrap=True):
    """Whether one segment of the paper's quartic (any b4) ends at the goal (or a whole turn from it): the exact b4
    interval of reachability.hpp, a different code path from the maneuver planner."""
    for k in (-1, 0, 1) if wrap else (0,):
        try:
            if ffplan.b4_interval(p, theta_in, goal + 2 * np.pi * k, None) is not None:
                return True, k
        except ffplan.FfplanError:
            pass
    return False, None


# ---- ffplan plan with [maneuver] ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plan_run(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("maneuver")
    (cwd / "m.toml").write_text(TOML)
    res = run(["plan", "--config", "m.toml", "--out", "out", "--json"], cwd)
    assert res.returncode == 0, res.stderr
    return cwd, json.loads(res.stdout)


def test_plan_maneuver_json_segments_waypoints_and_check(plan_run):
    cwd, doc = plan_run
    mv = doc["maneuver"]
    n = mv["segments"]
    assert 2 <= n <= 4 and n >= mv["lower_bound_segments"] >= 1
    segs = mv["segment_list"]
    assert len(segs) == n
    # the segments chain: each starts where the previous ends, times add up to T
    assert segs[0]["theta_start_deg"] == pytest.approx([10, 40, 45], abs=1e-9)
    for a, b in zip(segs, segs[1:]):
        assert b["theta_start_deg"] == pytest.approx(a["theta_end_deg"], abs=1e-9)
        assert b["t_start_s"] == pytest.approx(a["t_start_s"] + a["T_s"], rel=1e-12)
    assert sum(s["T_s"] for s in segs) == pytest.approx(doc["input"]["T_s"], rel=1e-12)
    # the end is the goal up to whole turns (wrap), the arm exactly at the goal's q
    end = np.array(segs[-1]["theta_end_deg"])
    assert wrapped_deg(end - [60, 90, 95]) == pytest.approx([0, 0, 0], abs=1e-7)
    assert segs[-1]["q_end_deg"] == pytest.approx([30, 5], abs=1e-7)
    # every waypoint within the ranges; each margin positive
    for s in segs:
        assert all(-170 <= q <= 170 for q in s["q_end_deg"]) and s["margin"] > 0
    assert doc["verify"]["max_error_rad"] < 1e-6
    assert doc["limits"]["q_range_deg"] == [[-170, 170], [-170, 170]]


def test_plan_maneuver_trajectory_files(plan_run):
    cwd, doc = plan_run
    out = cwd / "out"
    with open(out / "trajectory.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    q = np.array([[float(r["q1_rad"]), float(r["q2_rad"])] for r in rows])
    th = np.array([[float(r[f"theta{j}_rad"]) for j in range(3)] for r in rows])
    assert t[0] == 0 and t[-1] == pytest.approx(doc["input"]["T_s"], rel=1e-12)
    assert np.all(np.abs(q) <= 170 * DEG + 1e-9)  # the ranges hold on every sample
    # q columns are the relative angles of the theta columns (first principles)
    assert np.allclose(q, np.column_stack([th[:, 1] - th[:, 0], th[:, 2] - th[:, 1]]), atol=1e-12)
    assert th[-1] == pytest.approx(np.radians(doc["maneuver"]["theta_end_deg"]), abs=1e-9)
    # at rest at every junction: the rates change sign through zero; sample near each by finite differences of theta
    for s in doc["maneuver"]["segment_list"][1:]:
        k = int(np.argmin(np.abs(t - s["t_start_s"])))
        step = t[1] - t[0]
        assert np.max(np.abs(th[min(k + 1, len(t) - 1)] - th[max(k - 1, 0)])) / (2 * step) < 5e-3  # rad/s, near rest
    for name in ("trajectory.json", "joint_trajectory.yaml", "attitude.aem"):
        assert (out / name).stat().st_size > 1000, name
    j = json.loads((out / "trajectory.json").read_text())
    assert j["maneuver"]["segments"] == doc["maneuver"]["segments"]


def test_plan_maneuver_figures_and_gif(plan_run):
    cwd, doc = plan_run
    out = cwd / "out"
    for name in MANEUVER_FIGS:
        w, h = png_size(out / name)
        assert w >= 600 and h >= 400, name
    gif = (out / "motion.gif").read_bytes()
    assert gif[:6] in (b"GIF87a", b"GIF89a")
    assert {os.path.basename(f) for f in doc["files"]} >= set(MANEUVER_FIGS) | {"motion.gif", "trajectory.csv"}


def test_plan_maneuver_text_lists_each_segment(tmp_path):
    (tmp_path / "m.toml").write_text(TOML)
    res = run(["plan", "--config", "m.toml", "--out", "o", "--no-figures"], tmp_path)
    assert res.returncode == 0, res.stderr
    out = res.stdout
    assert "rest-to-rest segments (max_segments = 4)" in out and "lower bound" in out
    assert "waypoint at its end: theta (deg)" in out and "CVODE attitude check" in out
    rows = [ln for ln in out.splitlines() if ln.strip()[:1].isdigit() and "(" in ln]
    assert 2 <= len(rows) <= 4
    assert rows[-1].rstrip().endswith("(  30.00,    5.00)")


def test_paper_example_stays_a_single_plan_and_max_segments_option(tmp_path):
    ex = run(["config-example"], tmp_path).stdout
    (tmp_path / "p.toml").write_text(ex)
    res = run(["plan", "--config", "p.toml", "--out", "o", "--no-figures", "--json"], tmp_path)
    assert res.returncode == 0 and "maneuver" not in json.loads(res.stdout)
    res = run(["plan", "--config", "p.toml", "--out", "o", "--no-figures", "--json", "--max-segments", "3"], tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["input"]["max_segments"] == 3 and 1 <= doc["maneuver"]["segments"] <= 3
    # the same goal through the Python API (the CLI adds nothing to the planning)
    p = ffplan.SystemParams.paper_example()
    man = ffplan.plan_maneuver(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]), max_segments=3, T=10.0)
    assert doc["maneuver"]["segments"] == len(man.segments)


def test_goal_beyond_one_segment_hint_and_maneuver(tmp_path):
    """A goal no single quartic reaches: the single plan refuses (exit 3) and says a maneuver may; the maneuver
    plans it with >= 2 segments."""
    p = ffplan.SystemParams.paper_example()
    goal = np.radians([150.0, 180.0, 185.0])
    assert not single_quartic_reaches(p, np.radians([10, 40, 45]), goal)[0]
    single = TOML.split("[maneuver]")[0].replace("[60.0, 90.0, 95.0]", "[150.0, 180.0, 185.0]")
    single += "[timing]\nT_s = 10.0\n"
    (tmp_path / "s.toml").write_text(single)
    clean_failure(run(["plan", "--config", "s.toml", "--out", "o", "--no-figures"], tmp_path), 3,
                  "a maneuver of several segments may reach it", "--max-segments")
    res = run(["plan", "--config", "s.toml", "--out", "o", "--no-figures", "--json", "--max-segments", "8"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["maneuver"]["segments"] >= 2


def edit(old, new):
    assert old in TOML, old
    return TOML.replace(old, new)


@pytest.mark.parametrize("label,text,code,needles", [
    ("budget", edit("max_segments = 4", "max_segments = 2").replace("[60.0, 90.0, 95.0]", "[150.0, 180.0, 185.0]"),
     3, ["SegmentBudget", "segment budget blocks", "max_segments = 2"]),
    ("ranges", edit("170.0", "120.0").replace("170.0", "120.0").replace("max_segments = 4", "max_segments = 8")
     .replace("[60.0, 90.0, 95.0]", "[-150.0, -120.0, -115.0]"), 3, ["joint ranges block", "q1_range_deg"]),
    ("branch", edit("[60.0, 90.0, 95.0]", "[60.0, 90.0, 85.0]"), 3, ["DifferentBranches", "branch of the inverse"]),
    ("goal outside range", edit("[60.0, 90.0, 95.0]", "[60.0, 250.0, 255.0]"), 2,
     ["q1_range_deg = [-170, 170]", "goal's q1 = 190 deg"]),
    ("zero segments", edit("max_segments = 4", "max_segments = 0"), 2, ["[maneuver] max_segments", "got 0"]),
    ("nine segments", edit("max_segments = 4", "max_segments = 9"), 2, ["between 1 and 8", "got 9"]),
    ("float segments", edit("max_segments = 4", "max_segments = 4.5"), 2, ["must be an integer", "4.5"]),
    ("bad wrap", edit("max_segments = 4", "max_segments = 4\nwrap = \"yes\""), 2, ["[maneuver] wrap", "'yes'"]),
    ("unknown key", edit("max_segments = 4", "max_segment = 4"), 2, ["unknown key [maneuver] max_segment"]),
    ("offset mount", edit("r = [0.0, 0.5, 0.5]", "r = [0.5, 0.5, 0.5]"), 2, ["r[0] = 0", "CM mount"]),
    ("b4", TOML + "[shape]\nb4 = 2.0\n", 2, ["[shape] b4 = 2", "does not apply"]),
    ("numeric", TOML + "[planner]\nmethod = \"numeric\"\n", 2, ["method = \"numeric\"", "does not apply"]),
    ("range reversed", edit("q1_range_deg = [-170.0, 170.0]", "q1_range_deg = [170.0, -170.0]"), 2,
     ["q1_range_deg = [170, -170]", "lo < hi"]),
    ("T too short", TOML + "tau_max_Nm = [1.0, 1.0]\nq_dot_max_deg_s = [28.6, 28.6]\n[timing]\nT_s = 5.0\n", 3,
     ["T_s = 5", "shorter than the shortest maneuver within [limits]"]),
    ("min margin", TOML + "[planner]\nmin_margin = 0.9\n", 3, ["min_margin = 0.9"]),
])
def test_maneuver_file_refusals_one_line(tmp_path, label, text, code, needles):
    (tmp_path / "m.toml").write_text(text)
    clean_failure(run(["plan", "--config", "m.toml", "--out", "o", "--no-figures"], tmp_path), code, *needles)
    assert not (tmp_path / "o" / "trajectory.csv").exists()


def test_maneuver_options_refused_for_the_offset_mount(tmp_path):
    ex = run(["config-example", "offset_mount"], tmp_path).stdout
    (tmp_path / "o.toml").write_text(ex)
    clean_failure(run(["plan", "--config", "o.toml", "--max-segments", "3", "--no-figures"], tmp_path), 2,
                  "--max-segments 3", "CM")
    clean_failure(run(["plan", "--config", "o.toml", "--max-segments", "0"], tmp_path), 2, "--max-segments")


def test_limits_give_the_shortest_maneuver_within_them(tmp_path):
    """With torque and rate bounds and no T_s: the rates of the 1 kHz samples reach a bound (usage 1), none beyond,
    computed here from the CSV by finite differences of q (first principles, not the report's peaks)."""
    text = TOML + "tau_max_Nm = [1.0, 1.0]\nq_dot_max_deg_s = [20.0, 20.0]\n"
    (tmp_path / "m.toml").write_text(text)
    res = run(["plan", "--config", "m.toml", "--out", "o", "--no-figures", "--json", "--rate", "1000"], tmp_path)
    assert res.returncode == 0, res.stderr
    with open(tmp_path / "o" / "trajectory.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    q = np.array([[float(r["q1_rad"]), float(r["q2_rad"])] for r in rows])
    qd = np.diff(q, axis=0) / np.diff(t)[:, None]
    peak = np.max(np.abs(qd)) / (20 * DEG)
    assert 0.98 < peak < 1.0 + 1e-3, peak
    doc = json.loads(res.stdout)
    assert doc["limits"]["duration"] == "minimum" and doc["limits"]["active"][0]["usage"] == pytest.approx(1, abs=1e-3)


def test_law_time_optimal_needs_core_support_or_works(tmp_path):
    text = TOML + "tau_max_Nm = [1.0, 1.0]\nq_dot_max_deg_s = [28.6, 28.6]\n[timing]\nlaw = \"time_optimal\"\n"
    (tmp_path / "m.toml").write_text(text)
    res = run(["plan", "--config", "m.toml", "--out", "o", "--no-figures"], tmp_path)
    if res.returncode != 0:  # the core cannot re-time a Maneuver yet: one line saying so
        clean_failure(res, 2, "retime of a maneuver")


# ---- ffplan maneuver-map ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def map_run(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("map")
    res = run(["maneuver-map", "--out", "out", "--json"], cwd)
    assert res.returncode == 0, res.stderr
    return cwd, res, json.loads(res.stdout)


def test_map_default_is_the_paper_start_on_a_1_deg_grid(map_run):
    cwd, res, doc = map_run
    i = doc["input"]
    assert i["theta_in_deg"] == pytest.approx([10, 40, 45]) and i["goal_q_deg"] == pytest.approx([30, 5])
    assert i["q_range_deg"] == [[-170, 170], [-170, 170]] and i["max_segments"] == 8
    th = [r["theta0_fin_deg"] for r in doc["table"]]
    assert th == pytest.approx(list(range(-180, 180)))
    d = doc["distribution"]
    assert sum(d["segments"].values()) + sum(d["refused"].values()) == 360
    # with the arm back in its pose one segment never suffices: dw = d theta0 while one segment turns the spacecraft
    # by -((alpha1 + alpha2) + 2 alpha3 mean h) dw / alpha0, a factor < 0 (docs/maneuver.md)
    assert "1" not in d["segments"]
    for r in doc["table"]:
        if r["segments"] is not None:
            assert r["lower_bound_segments"] <= r["segments"] <= 8
    assert "refused" not in res.stderr and res.stderr.count("\r") == 0  # no progress bar off a terminal


def test_map_csv_and_figure(map_run):
    cwd, res, doc = map_run
    with open(cwd / "out" / "maneuver_map.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 360
    for r, j in zip(rows, doc["table"]):
        assert float(r["theta0_fin_deg"]) == j["theta0_fin_deg"]
        assert (r["segments"] == "") == (j["segments"] is None)
        if j["segments"] is not None:
            assert int(r["segments"]) == j["segments"] and int(r["lower_bound_segments"]) == j["lower_bound_segments"]
    w, h = png_size(cwd / "out" / "maneuver_map.png")
    assert w >= 1000 and h >= 500


def test_map_counts_against_the_one_segment_reachable_set(tmp_path):
    """Goal arm pose (105, 10) deg (the paper's goal pose): where one quartic reaches the goal (the exact b4
    interval, computed here) the map needs 1 segment, elsewhere >= 2; never below its lower bound. q1's range is
    wide (the paper's path swings q1 to about 176 deg), so that the single quartic stays within it."""
    res = run(["maneuver-map", "--goal-q-deg", "105", "10", "--q1-range-deg", "-200", "200", "--step-deg", "2",
               "--out", "o", "--json", "--no-figures"], tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    p = ffplan.SystemParams.paper_example()
    start = np.radians([10, 40, 45])
    inside = 0
    for r in doc["table"]:
        x = math.radians(r["theta0_fin_deg"])
        goal = np.array([x, x + 105 * DEG, x + 115 * DEG])
        one, _ = single_quartic_reaches(p, start, goal)
        if one:
            inside += 1
            assert r["segments"] == 1, r
        else:
            assert r["segments"] is None or r["segments"] >= 2, r
        if r["segments"] is not None:
            assert r["segments"] >= r["lower_bound_segments"]
    assert inside >= 3  # the interval around the paper's -45 deg


def test_map_wider_ranges_need_no_more_segments(tmp_path):
    """Widening the joint ranges loosens the lower bound (the bound's |dw| grows with the ranges), and a goal
    planned within +-120 deg is planned within +-170 deg too (a coarse grid, two runs)."""
    docs = {}
    for rng in ("120", "170"):
        res = run(["maneuver-map", "--q1-range-deg", f"-{rng}", rng, "--q2-range-deg", f"-{rng}", rng, "--step-deg",
                   "15", "--out", rng, "--json", "--no-figures"], tmp_path)
        assert res.returncode == 0, res.stderr
        docs[rng] = json.loads(res.stdout)
    for a, b in zip(docs["120"]["table"], docs["170"]["table"]):
        if a["segments"] is not None:
            assert b["segments"] is not None
        assert (a["lower_bound_segments"] or 0) >= (b["lower_bound_segments"] or 0)  # the bound loosens with range


@pytest.mark.parametrize("args,code,needles", [
    (["--step-deg", "0"], 2, ["--step-deg"]),
    (["--step-deg", "0.01"], 2, ["at most 3600"]),
    (["--q1-range-deg", "10", "-10"], 2, ["--q1-range-deg 10 -10", "low end"]),
    (["--goal-q-deg", "200", "5"], 2, ["--q1-range-deg [-170, 170]", "goal's q1 = 200 deg"]),
    (["--start-deg", "10", "250", "255"], 2, ["start's q1 = 240 deg"]),
    (["--goal-q-deg", "30", "-5"], 3, ["DifferentBranches", "every final attitude"]),
    (["--start-deg", "nan", "1", "2"], 2, ["--start-deg", "finite"]),
    (["--max-segments", "9"], 2, ["--max-segments"]),
    (["--start-deg", "1", "2"], 2, ["--start-deg"]),
    (["--config", "missing.toml"], 2, ["cannot read missing.toml"]),
    (["--max-segments", "1", "--step-deg", "30"], 3, ["no final attitude", "within 1 segment "]),
])
def test_map_bad_input_one_line(tmp_path, args, code, needles):
    clean_failure(run(["maneuver-map", "--out", "o", "--no-figures", *args], tmp_path), code, *needles)


def test_map_offset_mount_config_refused(tmp_path):
    (tmp_path / "o.toml").write_text(run(["config-example", "offset_mount"], tmp_path).stdout)
    clean_failure(run(["maneuver-map", "--config", "o.toml", "--no-figures"], tmp_path), 2, "r[0] = 0.5", "CM mount")


def test_map_takes_a_maneuver_file(tmp_path):
    """--config: the file's system, start, goal arm pose (its goal's q = (30, 5) deg), ranges and max_segments."""
    (tmp_path / "m.toml").write_text(TOML)
    res = run(["maneuver-map", "--config", "m.toml", "--step-deg", "30", "--json", "--no-figures", "--out", "o"],
              tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["input"]["goal_q_deg"] == pytest.approx([30, 5]) and doc["input"]["max_segments"] == 4
    assert len(doc["table"]) == 12
