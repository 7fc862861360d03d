"""The command line end to end, in temporary folders, as a user would run it."""
import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest

from conftest import DEG, run_cli

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
TRAJECTORY_FILES = {"trajectory.csv", "trajectory.json", "joint_trajectory.yaml", "attitude.aem"}
FIGS = ["fig2_motion.png", "fig3_angles.png", "fig4_rates.png", "fig5_tau2_forearm.png", "fig6_tau1_upper_arm.png"]

GOOD_TOML = """\
[params]
m = [40.0, 4.0, 3.0]
I = [1.667, 0.333, 0.250]
l = [0.5, 0.5, 0.5]
r = [0.0, 0.5, 0.5]
[start]
theta_deg = [10.0, 40.0, 45.0]
[goal]
theta_deg = [-45.0, 60.0, 70.0]
[timing]
T_s = 10.0
[shape]
b4 = 1.0
"""


def assert_clean_failure(res, code, *needles):
    assert res.returncode == code, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: "), lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("example")
    res = run_cli(["example"], cwd=cwd, console_script=True)  # default output folder ./ffplan-out
    return cwd, res


def test_example_prints_the_summary(example_run):
    _, res = example_run
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""
    out = res.stdout
    assert f"h_in  = {np.cos(5 * DEG):.6f}" in out and f"h_fin = {np.cos(10 * DEG):.6f}" in out
    for word in ("b0 =", "b4 = 1", "peak |tau_1|", "peak |tau_2|", "peak |q1_dot|", "CVODE attitude check", "ffplan-out"):
        assert word in out, word
    err = float(out.split("max |error| = ")[1].split()[0])
    assert 0 <= err < 1e-7


def test_example_writes_figures_gif_csv_json(example_run):
    cwd, _ = example_run
    out = cwd / "ffplan-out"
    for name in FIGS:
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10_000, name
    from PIL import Image

    for name in FIGS:
        with Image.open(out / name) as im:
            assert im.size[0] >= 600 and im.size[1] >= 400
            # not a blank page: many distinct colours
            px = np.asarray(im.convert("RGB").resize((120, 80))).reshape(-1, 3)
            assert len(np.unique(px, axis=0)) > 20
    with Image.open(out / "motion.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames >= 10
    with open(out / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    assert header[:4] == ["t_s", "theta0_rad", "theta1_rad", "theta2_rad"] and "tau1_Nm" in header and "tau2_Nm" in header
    assert body.shape == (501, len(header))
    np.testing.assert_allclose(body[0, 1:4], np.array([10, 40, 45]) * DEG, atol=1e-11)
    np.testing.assert_allclose(body[-1, 1:4], np.array([-45, 60, 70]) * DEG, atol=1e-10)
    doc = json.loads((out / "trajectory.json").read_text())
    assert np.array(doc["trajectory"]["theta"]).shape == (501, 3)
    assert np.array(doc["trajectory"]["tau"]).shape == (501, 2)
    assert doc["plan"]["h_in"] == pytest.approx(np.cos(5 * DEG), abs=1e-12)
    assert doc["units"]["theta"] == "rad"


def test_plan_config_json_matches_the_example(tmp_path, example_run):
    cfg = tmp_path / "m.toml"
    cfg.write_text(GOOD_TOML)
    res = run_cli(["plan", "--config", str(cfg), "--out", "out dir", "--json", "--no-gif", "--samples", "51"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["plan"]["h_fin"] == pytest.approx(np.cos(10 * DEG), abs=1e-12)
    assert len(s["plan"]["b"]) == 5
    assert s["verify"]["max_error_rad"] < 1e-7
    assert s["input"]["theta_fin_deg"] == pytest.approx([-45, 60, 70])
    files = [Path(f) for f in s["files"]]
    assert {f.name for f in files} == set(FIGS) | set(TRAJECTORY_FILES)
    assert all((tmp_path / f).stat().st_size > 0 for f in files)
    ex = json.loads((example_run[0] / "ffplan-out" / "trajectory.json").read_text())
    assert s["plan"]["b"] == pytest.approx(ex["plan"]["b"], rel=1e-14)
    for k in ("tau_Nm", "q_dot_deg_s", "theta0_dot_deg_s"):
        assert s["peaks"][k] == pytest.approx(ex["peaks"][k], rel=1e-14), k


def test_config_example_is_the_shipped_file_and_plans(tmp_path):
    res = run_cli(["config-example"], cwd=tmp_path)
    assert res.returncode == 0 and "[params]" in res.stdout and "theta_deg" in res.stdout
    (tmp_path / "ex.toml").write_text(res.stdout)
    res2 = run_cli(["plan", "--config", "ex.toml", "--json", "--no-gif", "--samples", "11"], cwd=tmp_path)
    assert res2.returncode == 0, res2.stderr
    assert json.loads(res2.stdout)["input"]["T_s"] == 10.0
    assert (tmp_path / "ffplan-out" / "fig3_angles.png").stat().st_size > 0


def test_help_and_usage(tmp_path):
    res = run_cli(["--help"], cwd=tmp_path)
    assert res.returncode == 0
    for word in ("example", "plan", "config-example", "exit codes", "degrees"):
        assert word in res.stdout
    res = run_cli(["plan", "--help"], cwd=tmp_path)
    assert res.returncode == 0 and "--config" in res.stdout and "--json" in res.stdout and "--out" in res.stdout
    res = run_cli([], cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    res = run_cli(["plan"], cwd=tmp_path)
    assert res.returncode == 2 and "--config" in res.stderr and "Traceback" not in res.stderr
    res = run_cli(["example", "--samples", "x"], cwd=tmp_path)
    assert res.returncode == 2 and "--samples" in res.stderr and "Traceback" not in res.stderr


def edit(old, new):
    assert old in GOOD_TOML
    return GOOD_TOML.replace(old, new)


BAD_CONFIGS = [
    ("missing section", edit("[goal]\ntheta_deg = [-45.0, 60.0, 70.0]\n", ""), "missing [goal] section"),
    ("missing key", edit("T_s = 10.0\n", ""), "missing [timing] T_s"),
    ("missing params key", edit("I = [1.667, 0.333, 0.250]\n", ""), "missing [params] I"),
    ("negative mass", edit("m = [40.0, 4.0, 3.0]", "m = [40.0, -4.0, 3.0]"), "[params] m[1] = -4: m1 (upper-arm mass) must be > 0"),
    ("zero inertia", edit("I = [1.667, 0.333, 0.250]", "I = [1.667, 0.333, 0]"), "[params] I[2] = 0: I2"),
    ("negative length", edit("l = [0.5, 0.5, 0.5]", "l = [0.5, -0.5, 0.5]"), "[params] l[1]"),
    ("string in array", edit("r = [0.0, 0.5, 0.5]", 'r = [0.0, "half", 0.5]'), "[params] r[1] must be a number, got 'half'"),
    ("string value", edit("T_s = 10.0", 'T_s = "ten"'), "[timing] T_s must be a number, got 'ten'"),
    ("boolean", edit("b4 = 1.0", "b4 = true"), "[shape] b4 must be a number, got true"),
    ("scalar for array", edit("theta_deg = [10.0, 40.0, 45.0]", "theta_deg = 10.0"), "[start] theta_deg must be an array of 3 numbers"),
    ("wrong length", edit("theta_deg = [-45.0, 60.0, 70.0]", "theta_deg = [-45.0, 60.0]"), "[goal] theta_deg must have 3 entries, got 2"),
    ("nan", edit("theta_deg = [-45.0, 60.0, 70.0]", "theta_deg = [nan, 60.0, 70.0]"), "[goal] theta_deg[0] must be finite"),
    ("inf", edit("m = [40.0, 4.0, 3.0]", "m = [inf, 4.0, 3.0]"), "[params] m[0] must be finite"),
    ("zero duration", edit("T_s = 10.0", "T_s = 0"), "[timing] T_s must be > 0 s"),
    ("unknown key", edit("b4 = 1.0", "b5 = 1.0"), "unknown key [shape] b5"),
    ("unknown section", GOOD_TOML + "[extra]\nx = 1\n", "unknown section [extra]"),
    ("section not a table", "timing = 3\n" + edit("[timing]\nT_s = 10.0\n", ""), "[timing] must be a table"),
    ("invalid toml", edit("T_s = 10.0", "T_s = = 10"), "invalid TOML"),
]


@pytest.mark.parametrize("label,text,needle", BAD_CONFIGS, ids=[b[0] for b in BAD_CONFIGS])
def test_bad_config_gives_one_line_naming_the_field(tmp_path, label, text, needle):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    res = run_cli(["plan", "--config", "bad.toml", "--no-gif"], cwd=tmp_path)
    line = assert_clean_failure(res, 2, needle)
    assert "bad.toml" in line
    assert not (tmp_path / "ffplan-out").exists()


def test_unreadable_config_files(tmp_path):
    res = run_cli(["plan", "--config", "nope.toml"], cwd=tmp_path)
    assert_clean_failure(res, 2, "cannot read nope.toml", "No such file")
    (tmp_path / "adir.toml").mkdir()
    res = run_cli(["plan", "--config", "adir.toml"], cwd=tmp_path)
    assert_clean_failure(res, 2, "cannot read adir.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00garbage")
    res = run_cli(["plan", "--config", "bin.toml"], cwd=tmp_path)
    assert_clean_failure(res, 2, "bin.toml", "UTF-8")
    if os.geteuid() != 0:  # root reads files whatever their mode
        f = tmp_path / "locked.toml"
        f.write_text(GOOD_TOML)
        f.chmod(0)
        res = run_cli(["plan", "--config", "locked.toml"], cwd=tmp_path)
        assert_clean_failure(res, 2, "cannot read locked.toml")


def test_unplannable_goal_exits_3(tmp_path):
    cfg = tmp_path / "far.toml"
    cfg.write_text(edit("theta_deg = [-45.0, 60.0, 70.0]", "theta_deg = [-100.0, 60.0, 70.0]"))
    res = run_cli(["plan", "--config", "far.toml"], cwd=tmp_path)
    assert_clean_failure(res, 3, "cannot plan this goal (HOutOfRange)", "h ranges over")
    cfg.write_text(edit("theta_deg = [-45.0, 60.0, 70.0]", "theta_deg = [-45.0, 40.0, 70.0]"))
    res = run_cli(["plan", "--config", "far.toml"], cwd=tmp_path)
    assert_clean_failure(res, 3, "JointDoesNotMove")
    # r0 > 0: the analytic general planner and the numeric fallback both refuse this goal
    cfg.write_text(edit("r = [0.0, 0.5, 0.5]", "r = [0.3, 0.5, 0.5]").replace("[-45.0, 60.0, 70.0]", "[-100.0, 60.0, 70.0]"))
    res = run_cli(["plan", "--config", "far.toml", "--no-gif"], cwd=tmp_path)
    assert_clean_failure(res, 3, "cannot plan this goal (NoConvergence)", "the analytic planner refused",
                         "numeric fallback failed")


def test_unwritable_output_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    res = run_cli(["example", "--out", "file/sub", "--no-gif"], cwd=tmp_path)
    assert_clean_failure(res, 1, "cannot write to file/sub")


# ---- reach, sensitivity, and the reachability lines of example ---------------------------------


def assert_png(path, min_w=600, min_h=400):
    from PIL import Image

    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 10_000, path
    with Image.open(path) as im:
        assert im.size[0] >= min_w and im.size[1] >= min_h
        px = np.asarray(im.convert("RGB").resize((120, 80))).reshape(-1, 3)
        assert len(np.unique(px, axis=0)) > 20


def test_example_prints_the_exact_reachable_interval(example_run):
    import ffplan

    _, res = example_run
    p = ffplan.SystemParams.paper_example()
    R = ffplan.reachable_attitudes(p, np.array([10, 40, 45]) * DEG, 60 * DEG, 70 * DEG, b4_bounds=(-100, 100))
    iv = ffplan.b4_interval(p, np.array([10, 40, 45]) * DEG, np.array([-45, 60, 70]) * DEG)
    line = [ln for ln in res.stdout.splitlines() if "exact reachable theta0_fin" in ln]
    assert len(line) == 1 and f"({np.rad2deg(R.lo):.3f}, {np.rad2deg(R.hi):.3f}) deg" in line[0]
    assert f"({np.rad2deg(R.bound_lo):.3f}, {np.rad2deg(R.bound_hi):.3f}) deg" in line[0]
    line = [ln for ln in res.stdout.splitlines() if "exact feasible b4 for theta0_fin = -45 deg" in ln]
    assert len(line) == 1 and f"({iv.lo:.3f}, {iv.hi:.3f})" in line[0] and "b4 = 1 is inside" in line[0]


@pytest.fixture(scope="module")
def reach_run(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("reach")
    res = run_cli(["reach", "--degree", "4", "5", "--json"], cwd=cwd, console_script=True)
    return cwd, res


def test_reach_json_and_files(reach_run):
    import ffplan

    cwd, res = reach_run
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    doc = json.loads(res.stdout)
    p = ffplan.SystemParams.paper_example()
    th_in = np.array([10, 40, 45]) * DEG
    for entry, degree in zip(doc["reachable"], (4, 5)):
        R = ffplan.reachable_attitudes(p, th_in, 60 * DEG, 70 * DEG, degree=degree)
        assert entry["degree"] == degree and not entry["empty"]
        assert entry["lo_deg"] == pytest.approx(np.rad2deg(R.lo), abs=1e-9)
        assert entry["hi_deg"] == pytest.approx(np.rad2deg(R.hi), abs=1e-9)
        assert entry["at_hi"]["lower"]["kind"] in ("h=+1", "h=-1")
    assert doc["reachable"][1]["width_deg"] > doc["reachable"][0]["width_deg"]
    pb = doc["physical_bound_deg"]
    assert pb[0] < doc["reachable"][1]["lo_deg"] < doc["reachable"][1]["hi_deg"] < pb[1]
    assert doc["input"]["b4_bounds"] == [-100.0, 100.0]
    assert doc["goal_b4_interval"]["at_lo"]["kind"] == "b4_min"  # (-109, 110) is cut by the bounds
    assert doc["goal_b4_interval_unbounded"]["lo"] == pytest.approx(
        ffplan.b4_interval(p, th_in, np.array([-45, 60, 70]) * DEG).lo, abs=1e-12)
    out = cwd / "ffplan-out"
    assert {Path(f).name for f in doc["files"]} == {"reach_map.png", "reach_map.csv"}
    assert_png(out / "reach_map.png")
    with open(out / "reach_map.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["theta0_deg", "b4", "feasible"]
    body = np.array(rows[1:], dtype=float)
    n_x, n_b = doc["map"]["theta0_deg"][2], doc["map"]["b4"][2]
    assert body.shape == (n_x * n_b, 3) and set(np.unique(body[:, 2])) == {0.0, 1.0}
    # every feasible grid point lies inside the exact interval of its column, and inside the b4 bounds
    feas = body[body[:, 2] == 1]
    assert np.all(np.abs(feas[:, 1]) < 100)
    assert feas[:, 0].min() >= doc["reachable"][0]["lo_deg"] - 1e-9 and feas[:, 0].max() <= doc["reachable"][0]["hi_deg"]
    for x in feas[:: max(1, len(feas) // 7), 0]:
        iv = ffplan.b4_interval(p, th_in, np.array([x * DEG, 60 * DEG, 70 * DEG]), (-100, 100))
        col = feas[feas[:, 0] == x, 1]
        assert iv.lo < col.min() and col.max() < iv.hi


def test_reach_text_with_config_and_unbounded(tmp_path):
    cfg = tmp_path / "m.toml"
    cfg.write_text(GOOD_TOML)
    res = run_cli(["reach", "--config", "m.toml", "--b4-unbounded", "--theta0-step-deg", "1", "--b4-step", "5",
                   "--out", "r"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""  # fast: no progress bar
    out = res.stdout
    for word in ("physical bound of one segment", "degree  4: theta0_fin in (", "low end:", "high end:",
                 "goal theta0_fin = -45 deg", "b4 unbounded", "reach_map.png", "reach_map.csv"):
        assert word in out, word
    assert (tmp_path / "r" / "reach_map.png").stat().st_size > 0


@pytest.mark.parametrize(
    "args,code,needle",
    [
        (["--b4-unbounded", "--b4-min", "-5"], 2, "--b4-unbounded cannot be combined"),
        (["--b4-min", "5", "--b4-max", "1"], 2, "--b4-min < --b4-max"),
        (["--b4-min", "nan"], 2, "--b4-min"),
        (["--degree", "3"], 2, "4..11"),
        (["--degree", "five"], 2, "--degree"),
        (["--theta0-step-deg", "0"], 2, "--theta0-step-deg"),
        (["--theta0-step-deg", "1e-9"], 2, "at most 20001"),
        (["--b4-step", "-1"], 2, "--b4-step"),
        (["--config", "nope.toml"], 2, "cannot read nope.toml"),
    ],
)
def test_reach_bad_usage(tmp_path, args, code, needle):
    res = run_cli(["reach", *args], cwd=tmp_path)
    assert res.returncode == code, (res.stdout, res.stderr)
    assert "Traceback" not in res.stderr and res.stderr.strip().splitlines()[-1].startswith("error: ")
    assert needle in res.stderr
    assert not (tmp_path / "ffplan-out").exists()


def test_reach_unplannable_joints_exit_3(tmp_path):
    cfg = tmp_path / "still.toml"
    cfg.write_text(edit("theta_deg = [-45.0, 60.0, 70.0]", "theta_deg = [-45.0, 40.0, 70.0]"))
    res = run_cli(["reach", "--config", "still.toml"], cwd=tmp_path)
    assert_clean_failure(res, 3, "still.toml", "JointDoesNotMove")
    # r0 > 0 with the analytic planner forced: v(w) leaves the annulus for this goal
    cfg.write_text(edit("r = [0.0, 0.5, 0.5]", "r = [0.3, 0.5, 0.5]").replace("[-45.0, 60.0, 70.0]", "[-45.0, 40.0, 70.0]")
                   + '[planner]\nmethod = "analytic"\n')
    res = run_cli(["sensitivity", "--config", "still.toml"], cwd=tmp_path)
    assert_clean_failure(res, 3, "cannot plan this goal (HOutOfRange)", "v ranges over")


def test_sensitivity_command(tmp_path):
    res = run_cli(["sensitivity", "--out", "s"], cwd=tmp_path, console_script=True)
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""
    lines = res.stdout.splitlines()
    for name in ("m0", "I0", "m2", "I2"):
        assert sum(ln.split()[0] == name for ln in lines if ln.strip()) == 2, name  # one row in each table
    assert "-10%" in res.stdout and "+10%" in res.stdout and "final joint error" in res.stdout
    # the I0 row of the attitude table: |theta0_fin - theta0_in| e / (1 + e) in degrees (I0 theta0_ddot = -tau_1)
    i0 = [ln for ln in lines if ln.split() and ln.split()[0] == "I0"][0].split()[1:]
    expect = [55 * abs(e) / (1 + e) for e in (-0.1, -0.05, -0.01, 0.01, 0.05, 0.1)]
    np.testing.assert_allclose([float(x) for x in i0], expect, rtol=1e-3)
    assert_png(tmp_path / "s" / "sensitivity.png")
    res = run_cli(["sensitivity", "--json", "--out", "s"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert len(doc["records"]) == 24 and doc["records"][6]["name"] == "I0"
    assert doc["records"][6]["final_attitude_error_deg"] == pytest.approx(55 * 0.1 / 0.9, rel=1e-6)


def test_progress_bar_only_on_a_terminal(monkeypatch):
    import io

    from ffplan.cli.common import progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    for stream, shown in ((io.StringIO(), False), (Tty(), True)):
        monkeypatch.setattr("sys.stderr", stream)
        with progress(10, "sweep") as bar:
            for _ in range(10):
                bar.update(1)
        assert ("sweep" in stream.getvalue()) == shown, stream.getvalue()


def test_help_lists_the_new_commands(tmp_path):
    res = run_cli(["--help"], cwd=tmp_path)
    assert res.returncode == 0 and "reach" in res.stdout and "sensitivity" in res.stdout
    res = run_cli(["reach", "--help"], cwd=tmp_path)
    for opt in ("--degree", "--b4-min", "--b4-max", "--b4-unbounded", "--theta0-step-deg", "--b4-step", "--json"):
        assert opt in res.stdout, opt


def test_huge_and_endless_config_files_are_refused_quickly(tmp_path):
    big = tmp_path / "huge.toml"
    big.write_bytes(b"# " + b"x" * (3 << 20) + b"\n")  # 3 MiB of comment: valid TOML, but not a maneuver file
    res = run_cli(["plan", "--config", str(big)], cwd=tmp_path, timeout=30)
    assert_clean_failure(res, 2, "larger than 1024 KiB")
    res = run_cli(["plan", "--config", "/dev/zero"], cwd=tmp_path, timeout=30)  # endless: must not hang or eat memory
    assert_clean_failure(res, 2, "larger than 1024 KiB")
