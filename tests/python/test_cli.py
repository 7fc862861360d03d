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
    ("negative min_margin", GOOD_TOML + "[planner]\nmin_margin = -0.1\n", "[planner] min_margin must be in [0, 1)"),
    ("min_margin of 1", GOOD_TOML + "[planner]\nmin_margin = 1.0\n", "[planner] min_margin must be in [0, 1)"),
    ("nan min_margin", GOOD_TOML + "[planner]\nmin_margin = nan\n", "[planner] min_margin must be finite"),
    ("string min_margin", GOOD_TOML + '[planner]\nmin_margin = "big"\n', "[planner] min_margin must be a number"),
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
    assert_clean_failure(res, 2, "JointDoesNotMove")  # an input error (the core's category): exit 2, not 3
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


def test_reach_unmoving_joint_exits_2_and_unplannable_goal_3(tmp_path):
    cfg = tmp_path / "still.toml"
    cfg.write_text(edit("theta_deg = [-45.0, 60.0, 70.0]", "theta_deg = [-45.0, 40.0, 70.0]"))
    res = run_cli(["reach", "--config", "still.toml"], cwd=tmp_path)
    assert_clean_failure(res, 2, "still.toml", "JointDoesNotMove")  # an input error (the core's category)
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


# ---- issue 17, items 6-10: the families of inputs behind each escape ---------------------------------------------

import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from ffplan.cli import build_parser, main  # noqa: E402


def run_main(argv, capsys, monkeypatch, tmp_path):
    """The CLI in this process (fast, for the parser-level families): exit code, stdout, stderr."""
    monkeypatch.chdir(tmp_path)
    try:
        code = main(argv)
    except SystemExit as e:  # argparse
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


@settings(max_examples=300, deadline=None)
@given(x=st.floats(allow_nan=False, allow_infinity=False), notation=st.sampled_from(["repr", "e", "E", "f"]))
def test_numeric_options_take_any_finite_float_notation(x, notation):
    text = {"repr": repr(x), "e": f"{x:.17e}", "E": f"{x:.17E}", "f": f"{x:.17f}"}[notation]
    args = build_parser().parse_args(["reach", "--b4-min", text, "--b4-max", text])  # "-1e300" is a value
    assert args.b4_min == float(text) and args.b4_max == float(text)
    args = build_parser().parse_args(["reach", f"--b4-min={text}"])
    assert args.b4_min == float(text)


NOT_FINITE = ["nan", "-nan", "NaN", "inf", "-inf", "Infinity", "-Infinity", "1e999", "-1e999", "1e309", "-2e308"]
NOT_NUMBERS = ["0x10", "1e", "--", "one", "1,5", "", "-", "-e5"]


@pytest.mark.parametrize("opt", ["--b4-min", "--b4-max", "--theta0-step-deg", "--b4-step"])
@pytest.mark.parametrize("text", NOT_FINITE + NOT_NUMBERS)
def test_numeric_options_refuse_non_finite_and_non_numbers(opt, text, capsys, monkeypatch, tmp_path):
    code, out, err = run_main(["reach", opt, text], capsys, monkeypatch, tmp_path)
    assert code == 2 and "Traceback" not in err, err
    assert err.strip().splitlines()[-1].startswith("error: ") and (opt in err or "expected one argument" in err)
    assert not (tmp_path / "ffplan-out").exists()


@pytest.mark.parametrize("lo,hi", [(-1.7e308, 1.7e308), (-1e308, 1e308), (-9e307, 9e307), (-1.7976931348623157e308, 0),
                                   (0, 1.7976931348623157e308)])
def test_b4_ranges_whose_width_overflows_are_refused(lo, hi, capsys, monkeypatch, tmp_path):
    assert not math.isfinite(2 * (hi - lo))
    for argv in (["reach", f"--b4-min={lo!r}", f"--b4-max={hi!r}"], ["reach", "--b4-min", repr(lo), "--b4-max", repr(hi)]):
        code, out, err = run_main(argv, capsys, monkeypatch, tmp_path)
        assert code == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and "too wide" in lines[0], err


def test_huge_negative_b4_bounds_plan_the_map(tmp_path):
    res = run_cli(["reach", "--b4-min", "-1e300", "--b4-max", "1e300", "--json", "--no-figures"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["input"]["b4_bounds"] == [-1e300, 1e300]
    assert all(math.isfinite(x) for x in doc["map"]["b4"][:2])


def nested(depth, leaf="1.0"):
    return "[" * depth + leaf + "]" * depth


DEEP_FILES = [
    ("m 500 deep", edit("m = [40.0, 4.0, 3.0]", "m = " + nested(500)), "[params] m"),
    ("m 5 deep", edit("m = [40.0, 4.0, 3.0]", "m = " + nested(5)), "[params] m"),
    ("theta 5000 deep", edit("theta_deg = [10.0, 40.0, 45.0]", "theta_deg = " + nested(5000)), "[start] theta_deg"),
    ("T_s 500 deep", edit("T_s = 10.0", "T_s = " + nested(500)), "[timing] T_s"),
    ("inline tables 500 deep", edit("b4 = 1.0", "b4 = " + "{a = " * 500 + "1" + "}" * 500), "[shape] b4"),
    ("mixed 500 deep", edit("l = [0.5, 0.5, 0.5]", "l = " + "[{a = " * 250 + "1" + "}]" * 250), "[params] l"),
    ("deep in a new section", GOOD_TOML + "[extra]\nx = " + nested(800) + "\n", "[extra] x"),
]


@pytest.mark.parametrize("label,text,needle", DEEP_FILES, ids=[d[0] for d in DEEP_FILES])
def test_deeply_nested_files_name_the_key(label, text, needle, capsys, monkeypatch, tmp_path):
    (tmp_path / "deep.toml").write_text(text)
    for command in (["plan", "--config", "deep.toml"], ["reach", "--config", "deep.toml"],
                    ["sensitivity", "--config", "deep.toml"]):
        code, out, err = run_main(command, capsys, monkeypatch, tmp_path)
        assert code == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: deep.toml: ") and needle in lines[0], err
        assert "nested more than" in lines[0]


def test_deep_file_as_a_user_runs_it(tmp_path):
    (tmp_path / "deep.toml").write_text(edit("m = [40.0, 4.0, 3.0]", "m = " + nested(500)))
    for command in ("plan", "reach", "sensitivity"):
        res = run_cli([command, "--config", "deep.toml"], cwd=tmp_path)
        assert_clean_failure(res, 2, "deep.toml", "[params] m", "nested more than")


@pytest.mark.parametrize("depth", [1, 2, 3, 4, 5, 6, 40])
def test_nesting_limit_is_exact_and_brackets_in_strings_or_comments_do_not_count(depth, capsys, monkeypatch, tmp_path):
    from ffplan.config import MAX_NESTING, ConfigError, check_nesting

    text = "[params]\nm = " + nested(depth) + '  # ]]]] [[[[[[[[[[ \nx = "[[[[[[[[[[" \ny = \'[[[[[[[[\'\n' + \
        'z = """\n[[[[[[[[[\n"""\n[[goal]]\n'
    if depth > MAX_NESTING:
        with pytest.raises(ConfigError, match=r"\[params\] m: arrays nested more than"):
            check_nesting(text, "f.toml")
    else:
        check_nesting(text, "f.toml")
    if 1 < depth <= MAX_NESTING:  # nested arrays that the scan lets through are refused by the type check
        (tmp_path / "n.toml").write_text(edit("m = [40.0, 4.0, 3.0]", "m = [" + nested(depth - 1) + ", 4.0, 3.0]"))
        code, out, err = run_main(["plan", "--config", "n.toml"], capsys, monkeypatch, tmp_path)
        assert code == 2 and "[params] m[0] must be a number, got an array" in err, err


@pytest.mark.parametrize("b4", ["77.0", "1.0", "0", "-1e300"])
def test_b4_with_the_numeric_method_is_an_error(b4, tmp_path):
    from ffplan.config import ConfigError, parse_config
    import tomllib

    text = edit("b4 = 1.0", f"b4 = {b4}") + '[planner]\nmethod = "numeric"\n'
    with pytest.raises(ConfigError, match=r"\[shape\] b4 = .* does not apply to \[planner\] method = \"numeric\""):
        parse_config(tomllib.loads(text), "n.toml")
    for method in ("auto", "analytic"):  # b4 applies to these
        parse_config(tomllib.loads(text.replace('"numeric"', f'"{method}"')), "n.toml")
    parse_config(tomllib.loads(edit("[shape]\nb4 = 1.0\n", "") + '[planner]\nmethod = "numeric"\n'), "n.toml")


def test_b4_with_the_numeric_method_as_a_user_runs_it(tmp_path):
    (tmp_path / "n.toml").write_text(edit("b4 = 1.0", "b4 = 77.0") + '[planner]\nmethod = "numeric"\n')
    res = run_cli(["plan", "--config", "n.toml", "--no-figures"], cwd=tmp_path)
    assert_clean_failure(res, 2, "n.toml", "[shape] b4 = 77", "numeric")


OUTPUT_NAMES = sorted(["trajectory.csv", "trajectory.json", "joint_trajectory.yaml", "attitude.aem"])


@pytest.mark.parametrize("name", OUTPUT_NAMES)
@pytest.mark.parametrize("dangling", [False, True])
def test_outputs_never_follow_a_symlink(name, dangling, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    target = tmp_path / "precious.txt"
    if not dangling:
        target.write_text("keep me")
    (out / name).symlink_to(target)
    res = run_cli(["example", "--no-figures", "--out", "out"], cwd=tmp_path)
    assert_clean_failure(res, 2, f"out/{name}", "symbolic link")
    assert (out / name).is_symlink()
    assert (target.read_text() == "keep me") if not dangling else not target.exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary file left


def test_outputs_are_replaced_atomically_and_said_so(tmp_path):
    res = run_cli(["example", "--no-figures", "--samples", "11"], cwd=tmp_path)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    out = tmp_path / "ffplan-out"
    inode = {n: (out / n).stat().st_ino for n in OUTPUT_NAMES}
    res = run_cli(["example", "--no-figures", "--samples", "21"], cwd=tmp_path)
    assert res.returncode == 0
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("note: replaced 4 existing files in ffplan-out/")
    assert all(n in lines[0] for n in OUTPUT_NAMES)
    for n in OUTPUT_NAMES:  # a new file renamed over the old name, not the old one rewritten in place
        assert (out / n).stat().st_ino != inode[n], n
        assert oct((out / n).stat().st_mode & 0o777) == oct(0o666 & ~current_umask())
    assert len((out / "trajectory.csv").read_text().splitlines()) == 22
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def current_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


@pytest.mark.parametrize("command", [["example"], ["plan", "--config", "m.toml"], ["reach"], ["sensitivity"]])
@pytest.mark.parametrize("out,needle", [("", "empty name"), ("  ", "empty name"), ("afile", "is a file, not a folder"),
                                        ("alink", "is a file, not a folder"), ("dangling", "dangling symbolic link")])
def test_bad_out_folders(command, out, needle, capsys, monkeypatch, tmp_path):
    (tmp_path / "m.toml").write_text(GOOD_TOML)
    (tmp_path / "afile").write_text("x")
    (tmp_path / "alink").symlink_to(tmp_path / "afile")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    code, stdout, err = run_main([*command, "--out", out], capsys, monkeypatch, tmp_path)
    assert code == 2, err
    assert err.strip().splitlines()[-1].startswith("error: ") and needle in err
    assert (tmp_path / "afile").read_text() == "x" and not (tmp_path / "nowhere").exists()


def _core_category(fn):
    """The category the core gives a failure (None before the core has categories)."""
    import ffplan

    try:
        fn()
    except ffplan.FfplanError as e:
        cat = getattr(e, "category", None)
        return None if cat is None else getattr(cat, "name", str(cat).rsplit(".", 1)[-1])
    raise AssertionError("no error")


BAD_VALUES = [  # (label, edit of the file, needles): values the core refuses; exit 2 whatever the code
    ("degenerate coupling", ("l = [0.5, 0.5, 0.5]", "l = [0.5, 0.5, 0.0]"), ["alpha3"], ("l", 2, "0")),
    ("negative mass", ("m = [40.0, 4.0, 3.0]", "m = [40.0, 4.0, -3.0]"), ["m2"], ("m", 2, "-3")),
    ("huge mass", ("m = [40.0, 4.0, 3.0]", "m = [40.0, 4e13, 3.0]"), ["m1"], ("m", 1, "4e+13")),
    ("huge angle", ("theta_deg = [10.0, 40.0, 45.0]", "theta_deg = [10.0, 4e6, 45.0]"), ["AngleOutOfRange"], None),
    ("huge duration", ("T_s = 10.0", "T_s = 1e12"), ["DurationInvalid"], None),
]


@pytest.mark.parametrize("label,change,needles,field", BAD_VALUES, ids=[b[0] for b in BAD_VALUES])
def test_bad_values_exit_2_naming_field_and_value(label, change, needles, field, tmp_path):
    (tmp_path / "bad.toml").write_text(edit(*change))
    res = run_cli(["plan", "--config", "bad.toml", "--no-figures"], cwd=tmp_path)
    line = assert_clean_failure(res, 2, "bad.toml", *needles)
    import ffplan

    if field is not None and hasattr(ffplan, "ErrorCategory"):  # the core names the field (e.field = "l2"): the
        where = f"[params] {field[0]}[{field[1]}] = {field[2]}"     # file's key, index and value
        assert where in line, (where, line)


def test_exit_codes_follow_the_core_category(tmp_path):
    import ffplan

    p = ffplan.SystemParams.paper_example()
    cases = [  # (file edit, the same failure through the Python API)
        (("theta_deg = [-45.0, 60.0, 70.0]", "theta_deg = [-100.0, 60.0, 70.0]"),
         lambda: ffplan.plan(p, np.radians([10, 40, 45]), np.radians([-100, 60, 70]), 10.0, 1.0)),
        (("l = [0.5, 0.5, 0.5]", "l = [0.5, 0.5, 0.0]"),
         lambda: ffplan.plan(ffplan.SystemParams(p.m, p.I, [0.5, 0.5, 0.0], p.r), np.radians([10, 40, 45]),
                             np.radians([-45, 60, 70]), 10.0, 1.0)),
    ]
    for (old, new), fn in cases:
        cat = _core_category(fn)
        (tmp_path / "c.toml").write_text(edit(old, new))
        res = run_cli(["plan", "--config", "c.toml", "--no-figures", "--json"], cwd=tmp_path)
        doc = json.loads(res.stdout)
        assert set(doc) == {"error", "code", "category", "exit_code"}
        assert doc["exit_code"] == res.returncode and res.stderr.strip() == f"error: {doc['error']}"
        if cat is not None:
            assert doc["category"] == cat
        assert res.returncode == {"Input": 2, "Infeasible": 3, "Numerical": 3}[doc["category"]]


@pytest.mark.parametrize("argv,code,category", [
    (["plan", "--config", "nope.toml", "--json"], 2, "Input"),
    (["reach", "--b4-min", "nan", "--json"], 2, "Usage"),
    (["reach", "--b4-min", "5", "--b4-max", "1", "--json"], 2, "Usage"),
    (["example", "--json", "--out", ""], 2, "Usage"),
])
def test_json_failures_print_a_json_error_object(argv, code, category, tmp_path):
    res = run_cli(argv, cwd=tmp_path)
    assert res.returncode == code and "Traceback" not in res.stderr
    doc = json.loads(res.stdout)
    assert doc["exit_code"] == code and doc["category"] == category and doc["error"]
    assert res.stderr.strip().splitlines()[-1] == f"error: {doc['error']}"


# ---- issue 13, item 3: matplotlib and pillow are optional ---------------------------------------------------------


@pytest.fixture(scope="module")
def no_plot_env(tmp_path_factory):
    """An environment in which matplotlib and PIL cannot be imported (a sitecustomize shim)."""
    shim = tmp_path_factory.mktemp("shim")
    (shim / "sitecustomize.py").write_text("import sys\nsys.modules['matplotlib'] = None\nsys.modules['PIL'] = None\n")
    env = dict(os.environ, PYTHONPATH=str(shim), MPLBACKEND="Agg")
    return env


def run_without_plotting(args, env, cwd):
    return subprocess.run([sys.executable, "-m", "ffplan", *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)


def test_the_shim_hides_matplotlib(no_plot_env, tmp_path):
    res = subprocess.run([sys.executable, "-c", "import ffplan, ffplan.cli, ffplan.export\nimport matplotlib"],
                         env=no_plot_env, capture_output=True, text=True)
    assert res.returncode != 0 and "matplotlib" in res.stderr  # ffplan itself imports fine, matplotlib does not


@pytest.mark.parametrize("command", [["example"], ["plan", "--config", "m.toml"], ["reach"], ["sensitivity"],
                                     ["example", "--json"]])
def test_figures_without_matplotlib_say_what_to_install(command, no_plot_env, tmp_path):
    (tmp_path / "m.toml").write_text(GOOD_TOML)
    res = run_without_plotting(command, no_plot_env, tmp_path)
    assert_clean_failure(res, 2, "pip install 'ffplan[plot]'", "--no-figures")
    assert not (tmp_path / "ffplan-out").exists()


@pytest.mark.parametrize("command,files", [
    (["plan", "--config", "m.toml", "--json"], {"trajectory.csv", "trajectory.json", "joint_trajectory.yaml",
                                                "attitude.aem"}),
    (["reach", "--json"], {"reach_map.csv"}),
    (["sensitivity", "--json"], set()),
])
def test_commands_without_figures_work_without_matplotlib(command, files, no_plot_env, tmp_path):
    (tmp_path / "m.toml").write_text(GOOD_TOML)
    res = run_without_plotting([*command, "--no-figures"], no_plot_env, tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert {Path(f).name for f in doc["files"]} == files
    assert all((tmp_path / f).stat().st_size > 0 for f in doc["files"])


@pytest.mark.parametrize("max_error,theta0_shift,needle", [
    (1.556, 0.0, "CVODE check of Eq. 3"),     # issue 17 item 2: the check itself reports a large error
    (float("nan"), 0.0, "CVODE check of Eq. 3"),
    (2e-9, 0.0541, "CVODE attitude at T misses the goal"),   # issue 17 item 1: a plan that misses its goal
    (2e-9, -2e-6, "CVODE attitude at T misses the goal"),
])
def test_a_failed_plan_check_is_exit_1_not_0(max_error, theta0_shift, needle, capsys, monkeypatch, tmp_path):
    import ffplan
    from types import SimpleNamespace

    real = ffplan._core.verify_attitude

    def fake(params, plan, **kw):
        chk = real(params, plan, **kw)
        return SimpleNamespace(max_error=max_error, final_error=chk.final_error, steps=chk.steps,
                               rhs_evals=chk.rhs_evals, theta0_final=chk.theta0_final + theta0_shift)

    monkeypatch.setattr(ffplan._core, "verify_attitude", fake)
    code, out, err = run_main(["example", "--no-figures", "--samples", "11"], capsys, monkeypatch, tmp_path)
    assert code == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: paper_example.toml: plan check failed: ") and needle in lines[0]
    assert (tmp_path / "ffplan-out" / "trajectory.csv").exists()  # kept for inspection
    monkeypatch.setattr(ffplan._core, "verify_attitude", real)
    code, out, err = run_main(["example", "--no-figures", "--samples", "11"], capsys, monkeypatch, tmp_path)
    assert code == 0 and "plan check" not in err


def _toml_value():
    """TOML value texts: numbers, strings, booleans, arrays and inline tables nested up to about 10 deep."""
    leaf = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.integers(-10**30, 10**30).map(str), st.sampled_from(["true", "false", '"x"', "'[[['"]),
                     st.text(alphabet="ab[]{}#", max_size=6).map(lambda t: '"' + t + '"'))
    return st.recursive(leaf, lambda inner: st.one_of(
        st.lists(inner, max_size=4).map(lambda xs: "[" + ", ".join(xs) + "]"),
        st.lists(inner, min_size=1, max_size=3).map(lambda xs: "{" + ", ".join(f"k{i} = {x}" for i, x in enumerate(xs))
                                                     + "}")), max_leaves=30)


KEYS = [("m = [40.0, 4.0, 3.0]", "m"), ("theta_deg = [10.0, 40.0, 45.0]", "theta_deg"), ("T_s = 10.0", "T_s"),
        ("b4 = 1.0", "b4")]


@settings(max_examples=300, deadline=None)
@given(value=_toml_value(), where=st.sampled_from(KEYS), wrap=st.integers(0, 12))
def test_any_value_in_a_file_gives_a_maneuver_or_one_config_error(value, where, wrap, tmp_path_factory):
    from ffplan.config import ConfigError, load_config

    text = edit(where[0], f"{where[1]} = " + "[" * wrap + value + "]" * wrap)
    path = tmp_path_factory.mktemp("h") / "f.toml"
    path.write_text(text)
    try:
        load_config(path)
    except ConfigError as e:
        msg = str(e)
        assert "\n" not in msg and msg.startswith(f"{path}: ")


def test_low_margin_plans_warn_and_min_margin_refuses(tmp_path):
    import ffplan

    p = ffplan.SystemParams.paper_example()
    iv = ffplan.b4_interval(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]))
    b4 = iv.hi - 0.1  # near the edge of the feasible b4 interval: |h| comes close to 1 on the path
    margin = ffplan.plan(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]), 10.0, b4).margin
    assert margin < 1e-3
    (tmp_path / "edge.toml").write_text(edit("b4 = 1.0", f"b4 = {b4!r}"))
    res = run_cli(["plan", "--config", "edge.toml", "--no-figures", "--json"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["plan"]["low_margin"] is True
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: edge.toml: the plan's margin") and f"{margin:.3g}" in lines[0]
    (tmp_path / "m.toml").write_text(GOOD_TOML + "[planner]\nmin_margin = 0.01\n")  # the example's margin: 0.0038
    res = run_cli(["plan", "--config", "m.toml", "--no-figures"], cwd=tmp_path)
    assert_clean_failure(res, 3, "m.toml", "MarginTooSmall")
    (tmp_path / "m.toml").write_text(GOOD_TOML + "[planner]\nmin_margin = 0.001\n")
    res = run_cli(["plan", "--config", "m.toml", "--no-figures", "--out", "fresh"], cwd=tmp_path)
    assert res.returncode == 0 and res.stderr == "", res.stderr


# ---- issue 12, item 6: [limits] in maneuver files ------------------------------------------------------------------

Q_DOT_DEG = 28.6  # the shipped limits example: |tau_i| <= 1 N m, |q_dot_i| <= 28.6 deg/s, q1 in [-185, 185] deg
LIMITS_TOML = edit("T_s = 10.0\n", "") + f"""[limits]
tau_max_Nm = [1.0, 1.0]
q_dot_max_deg_s = [{Q_DOT_DEG}, {Q_DOT_DEG}]
q1_range_deg = [-185.0, 185.0]
"""


def limits_edit(old, new):
    assert old in LIMITS_TOML
    return LIMITS_TOML.replace(old, new)


def _shortest_quintic_by_scaling(n=200_001):
    """The shortest quintic T of the paper's path from the scaling laws applied to dense samples of the 10 s plan
    (rates ~ 1/T, torques ~ 1/T^2), with first-principles torques: independent of minimum_duration."""
    import ffplan
    from limits_reference import torques_fp

    p = ffplan.SystemParams.paper_example()
    pl = ffplan.plan(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]), 10.0, 1.0)
    s = pl.sample(np.linspace(0.0, 10.0, n))
    tau = torques_fp(p, s.q, s.q_dot, s.q_ddot)
    return max(10.0 * np.max(np.abs(s.q_dot)) / np.radians(Q_DOT_DEG), 10.0 * np.sqrt(np.max(np.abs(tau)) / 1.0))


def test_limits_file_end_to_end(tmp_path):
    import ffplan
    from limits_reference import torques_fp

    (tmp_path / "lim.toml").write_text(LIMITS_TOML)
    res = run_cli(["plan", "--config", "lim.toml", "--json", "--no-gif", "--samples", "51", "--rate", "1000"],
                  cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    lim = doc["limits"]
    # the same plan, independently: planned at 10 s, then the core's minimum_duration; and by the scaling laws
    p = ffplan.SystemParams.paper_example()
    L = ffplan.Limits(tau_max=(1.0, 1.0), q_dot_max=(np.radians(Q_DOT_DEG),) * 2,
                      q_range=((np.radians(-185), np.radians(185)), None))
    md = ffplan.minimum_duration(ffplan.plan(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]), 10.0, 1.0), L)
    assert lim["T_s"] == pytest.approx(md.T, rel=1e-12) and doc["input"]["T_s"] == lim["T_s"]
    assert lim["T_s"] == pytest.approx(_shortest_quintic_by_scaling(), rel=1e-6)
    assert lim["law"] == "quintic" and lim["duration"] == "minimum"
    (a,) = lim["active"]
    assert (a["kind"], a["joint"]) == ("rate", 1) and a["bound"] == pytest.approx(np.radians(Q_DOT_DEG), rel=1e-15)
    assert a["t_start_s"] == pytest.approx(md.active.t_start, abs=1e-5)  # a flat peak, located by golden section
    assert lim["bounds"]["q_dot_max_deg_s"] == pytest.approx([Q_DOT_DEG] * 2, rel=1e-14)
    assert lim["bounds"]["q_range_deg"][0] == pytest.approx([-185, 185], rel=1e-14) and lim["bounds"]["q_range_deg"][1] is None
    # the written 1 kHz trajectory meets every bound, torques from first principles; the active bound is reached
    traj = json.loads((tmp_path / "ffplan-out" / "trajectory.json").read_text())
    assert traj["limits"] == lim
    tr = {k: np.array(v) for k, v in traj["trajectory"].items()}
    tau = torques_fp(p, tr["q"], tr["q_dot"], tr["q_ddot"])
    assert np.max(np.abs(tau)) <= 1.0 + 1e-6
    rate_use = np.max(np.abs(tr["q_dot"]), axis=0) / np.radians(Q_DOT_DEG)
    assert np.max(rate_use) <= 1 + 1e-9 and rate_use[0] > 1 - 1e-5
    assert lim["usage"]["q_dot"] == pytest.approx(rate_use, abs=1e-5)
    assert lim["usage"]["tau"] == pytest.approx(np.max(np.abs(tau), axis=0), abs=1e-5)
    assert lim["q_extremes_deg"][0][1] == pytest.approx(np.degrees(np.max(tr["q"][:, 0])), abs=1e-3)
    assert tr["t"][-1] == pytest.approx(lim["T_s"], abs=1e-12)
    # the text summary: duration, active bound and usage
    res = run_cli(["plan", "--config", "lim.toml", "--no-figures", "--out", "txt"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert f"T = {md.T:.6g} s (the shortest within [limits])" in res.stdout
    assert "active: rate bound of joint 1, |q1_dot| <= 28.6 deg/s, t = " + f"{md.active.t_start:.3f} s" in res.stdout
    assert "peak usage" in res.stdout and "|tau_1| <= 1 N m: " in res.stdout


def test_duration_minimum_and_time_optimal_law(tmp_path):
    import ffplan
    from limits_reference import torques_fp

    (tmp_path / "a.toml").write_text(limits_edit("[timing]\n", '[timing]\nduration = "minimum"\n'))
    (tmp_path / "b.toml").write_text(limits_edit("[timing]\n", '[timing]\nlaw = "time_optimal"\n'))
    ta, tb = (json.loads(run_cli(["plan", "--config", f, "--json", "--no-figures", "--out", f[0], "--rate", "1000"],
                                 cwd=tmp_path).stdout) for f in ("a.toml", "b.toml"))
    assert ta["limits"]["T_s"] == pytest.approx(_shortest_quintic_by_scaling(), rel=1e-6)
    assert tb["limits"]["law"] == "time_optimal" and tb["limits"]["shortest_quintic_T_s"] == ta["limits"]["T_s"]
    # faster than the quintic, and no faster than the rate-only lower bound int max_j |q_j'(s)| / q_dot_max ds
    p = ffplan.SystemParams.paper_example()
    pl = ffplan.plan(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]), 10.0, 1.0)
    s = pl.sample(np.linspace(0, 10, 100_001))
    rate_only = np.trapezoid(np.max(np.abs(s.q_dot), axis=1) / np.radians(Q_DOT_DEG), s.t)
    assert rate_only < tb["limits"]["T_s"] < 0.85 * ta["limits"]["T_s"]
    kinds = {(x["kind"], x["joint"]) for x in tb["limits"]["active"]}
    assert {("torque", 1), ("rate", 1)} <= kinds and len(tb["limits"]["active"]) >= 3
    tr = {k: np.array(v) for k, v in json.loads((tmp_path / "b" / "trajectory.json").read_text())["trajectory"].items()}
    tau = torques_fp(p, tr["q"], tr["q_dot"], tr["q_ddot"])
    assert np.max(np.abs(tau)) <= 1 + 1e-6 and np.max(np.abs(tr["q_dot"])) <= np.radians(Q_DOT_DEG) * (1 + 1e-9)
    np.testing.assert_allclose(tr["theta"][-1], np.radians([-45, 60, 70]), atol=1e-9)


BAD_LIMITS = [  # (label, file text, exit code, needles)
    ("negative torque", limits_edit("tau_max_Nm = [1.0, 1.0]", "tau_max_Nm = [1.0, -1.0]"), 2,
     ["[limits] tau_max_Nm[1] = -1", "tau_max[1]"]),
    ("zero rate", limits_edit("q_dot_max_deg_s = [28.6, 28.6]", "q_dot_max_deg_s = [0, 28.6]"), 2,
     ["[limits] q_dot_max_deg_s[0] = 0", "> 0"]),
    ("negative acceleration", LIMITS_TOML + "q_ddot_max_deg_s2 = [5, -3]\n", 2, ["[limits] q_ddot_max_deg_s2[1] = -3"]),
    ("reversed range", limits_edit("q1_range_deg = [-185.0, 185.0]", "q1_range_deg = [185, -185]"), 2,
     ["[limits] q1_range_deg = [185, -185]", "lo < hi"]),
    ("nan bound", limits_edit("tau_max_Nm = [1.0, 1.0]", "tau_max_Nm = [nan, 1.0]"), 2,
     ["[limits] tau_max_Nm[0] must be finite"]),
    ("string bound", limits_edit("tau_max_Nm = [1.0, 1.0]", 'tau_max_Nm = [1.0, "one"]'), 2,
     ["[limits] tau_max_Nm[1] must be a number, got 'one'"]),
    ("three entries", limits_edit("tau_max_Nm = [1.0, 1.0]", "tau_max_Nm = [1.0, 1.0, 1.0]"), 2,
     ["[limits] tau_max_Nm must have 2 entries, got 3"]),
    ("scalar bound", limits_edit("tau_max_Nm = [1.0, 1.0]", "tau_max_Nm = 1.0"), 2,
     ["[limits] tau_max_Nm must be an array of 2 numbers"]),
    ("missing rate", limits_edit("q_dot_max_deg_s = [28.6, 28.6]\n", ""), 2, ["missing [limits] q_dot_max_deg_s"]),
    ("unknown key", LIMITS_TOML + "jerk_max = [1, 1]\n", 2, ["unknown key [limits] jerk_max"]),
    ("unknown law", limits_edit("[timing]\n", '[timing]\nlaw = "fast"\n'), 2, ["[timing] law must be one of", "'fast'"]),
    ("law without limits", edit("T_s = 10.0", 'T_s = 10.0\nlaw = "smooth"'), 2, ["[timing] law = 'smooth' needs a [limits]"]),
    ("minimum without limits", edit("T_s = 10.0", 'duration = "minimum"'), 2, ['duration = "minimum" needs a [limits]']),
    ("T and minimum", limits_edit("[timing]\n", '[timing]\nT_s = 20.0\nduration = "minimum"\n'), 2,
     ["[timing] T_s = 20 and duration"]),
    ("T with the time-optimal law", limits_edit("[timing]\n", '[timing]\nT_s = 20.0\nlaw = "time_optimal"\n'), 2,
     ["[timing] T_s = 20 does not apply to law = 'time_optimal'"]),
    ("time-optimal off the CM", limits_edit("[timing]\n", '[timing]\nlaw = "smooth"\n').replace(
        "r = [0.0, 0.5, 0.5]", "r = [0.3, 0.5, 0.5]"), 2, ["needs [params] r[0] = 0", "r[0] = 0.3"]),
    ("T too short", limits_edit("[timing]\n", "[timing]\nT_s = 10.0\n"), 2,
     ["[timing] T_s = 10 is shorter than the shortest quintic within [limits], 16.1"]),
    ("q1 out of range", limits_edit("q1_range_deg = [-185.0, 185.0]", "q1_range_deg = [-170, 170]"), 3,
     ["JointRangeViolated", "joint 1", "q1 = ", "178.1 deg) at t = "]),
    ("q2 out of range", LIMITS_TOML + "q2_range_deg = [0, 150]\n", 3, ["JointRangeViolated", "q2 = ", "155.3 deg) at t = "]),
    ("q1 out of range off the CM", limits_edit("q1_range_deg = [-185.0, 185.0]", "q1_range_deg = [-100, 100]").replace(
        "r = [0.0, 0.5, 0.5]", "r = [0.3, 0.5, 0.5]"), 3, ["JointRangeViolated", "q1 = 105 deg at t = 10 s"]),
]


@pytest.mark.parametrize("label,text,code,needles", BAD_LIMITS, ids=[b[0] for b in BAD_LIMITS])
def test_bad_limits_give_one_line_naming_key_and_value(label, text, code, needles, tmp_path):
    (tmp_path / "bad.toml").write_text(text)
    res = run_cli(["plan", "--config", "bad.toml", "--no-figures"], cwd=tmp_path)
    line = assert_clean_failure(res, code, "bad.toml", *needles)
    assert "\n" not in line
    assert not (tmp_path / "ffplan-out").exists()


def test_limits_range_violation_time_is_the_path_s(tmp_path):
    """The time in the message is that of the path at 10 s (no T_s): the plan there has q1 at the printed value."""
    import ffplan

    (tmp_path / "bad.toml").write_text(limits_edit("q1_range_deg = [-185.0, 185.0]", "q1_range_deg = [-170, 170]"))
    line = assert_clean_failure(run_cli(["plan", "--config", "bad.toml", "--no-figures", "--json"], cwd=tmp_path), 3)
    t = float(line.split(" at t = ")[1].split()[0])
    q1 = float(line.split("q1 = ")[-1].split()[0])
    pl = ffplan.plan(ffplan.SystemParams.paper_example(), np.radians([10, 40, 45]), np.radians([-45, 60, 70]), 10.0, 1.0)
    assert pl.sample(np.array([t])).q[0, 0] == pytest.approx(q1, abs=1e-5)
    dense = pl.sample(np.linspace(0, 10, 100_001)).q[:, 0]
    assert q1 == pytest.approx(np.max(dense), abs=1e-5) and q1 > np.radians(170)


def test_config_example_limits_example_plans_and_draws_the_bounds(tmp_path):
    res = run_cli(["config-example", "limits_example"], cwd=tmp_path)
    assert res.returncode == 0 and "[limits]" in res.stdout and "tau_max_Nm" in res.stdout
    (tmp_path / "lim.toml").write_text(res.stdout)
    res = run_cli(["plan", "--config", "lim.toml", "--no-gif", "--samples", "101"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "limits: law quintic" in res.stdout and "active: rate bound of joint 1" in res.stdout
    for name in ("fig4_rates.png", "fig5_tau2_forearm.png", "fig6_tau1_upper_arm.png"):
        assert_png(tmp_path / "ffplan-out" / name)


def test_figures_draw_the_bounds_as_dashed_lines():
    import ffplan
    from ffplan import figures

    p = ffplan.SystemParams.paper_example()
    L = ffplan.Limits(tau_max=(1.0, 0.7), q_dot_max=(0.5, 0.4))
    pl = ffplan.plan(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]), None, 1.0, limits=L)
    tr = pl.sample(np.linspace(0, pl.T, 101))

    def dashed_levels(fig):
        ax = fig.axes[0]
        out = sorted({round(float(ln.get_ydata()[0]), 9) for ln in ax.lines
                      if ln.get_linestyle() not in ("-", "None") and np.ptp(ln.get_ydata()) == 0})
        figures.plt.close(fig)
        return out

    assert dashed_levels(figures.fig6_tau1(tr, pl, L)) == [-1.0, 1.0]
    assert dashed_levels(figures.fig5_tau2(tr, pl, L)) == [-0.7, 0.7]
    levels = [round(float(np.degrees(x)), 9) for x in (0.5, 0.4)]
    assert dashed_levels(figures.fig4_rates(tr, pl, L)) == sorted([-levels[0], -levels[1], levels[1], levels[0]])
    assert dashed_levels(figures.fig6_tau1(tr, pl)) == []  # no limits: no bound lines


LIMIT_KEYS = [("tau_max_Nm = [1.0, 1.0]", "tau_max_Nm"), ("q_dot_max_deg_s = [28.6, 28.6]", "q_dot_max_deg_s"),
              ("q1_range_deg = [-185.0, 185.0]", "q1_range_deg")]


@settings(max_examples=200, deadline=None)
@given(value=_toml_value(), where=st.sampled_from(LIMIT_KEYS), wrap=st.integers(0, 3))
def test_any_limits_value_gives_a_maneuver_or_one_config_error(value, where, wrap, tmp_path_factory):
    from ffplan.config import ConfigError, load_config

    path = tmp_path_factory.mktemp("h") / "f.toml"
    path.write_text(limits_edit(where[0], f"{where[1]} = " + "[" * wrap + value + "]" * wrap))
    try:
        m = load_config(path)
    except ConfigError as e:
        msg = str(e)
        assert "\n" not in msg and msg.startswith(f"{path}: ")
        assert f"[limits] {where[1]}" in msg or "invalid TOML" in msg or "nested" in msg, msg
    else:
        assert m.limits is not None and m.T is None


def test_limits_off_the_cm_give_the_shortest_quintic(tmp_path):
    """r0 > 0: the general plan's shortest quintic; T by the scaling laws on dense samples of the 10 s plan."""
    import ffplan
    from limits_reference import torques_fp

    (tmp_path / "off.toml").write_text(limits_edit("r = [0.0, 0.5, 0.5]", "r = [0.3, 0.5, 0.5]"))
    res = run_cli(["plan", "--config", "off.toml", "--json", "--no-figures"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    lim = json.loads(res.stdout)["limits"]
    p0 = ffplan.SystemParams.paper_example()
    p = ffplan.SystemParams(p0.m, p0.I, p0.l, [0.3, 0.5, 0.5])
    s = ffplan.plan(p, np.radians([10, 40, 45]), np.radians([-45, 60, 70]), 10.0, 1.0).sample(np.linspace(0, 10, 100_001))
    tau = torques_fp(p, s.q, s.q_dot, s.q_ddot)
    T = max(10.0 * np.max(np.abs(s.q_dot)) / np.radians(Q_DOT_DEG), 10.0 * np.sqrt(np.max(np.abs(tau))))
    assert lim["T_s"] == pytest.approx(T, rel=1e-6)
    (a,) = lim["active"]
    assert a["source"] == "sampled" and a["usage"] == pytest.approx(1.0, abs=1e-6)


# ---- issue 11 items 5, 6: maneuvers of several segments (more in test_cli_maneuver.py) ----------------------------

def test_help_lists_maneuver_map_and_the_maneuver_options(capsys, monkeypatch, tmp_path):
    code, out, _ = run_main(["--help"], capsys, monkeypatch, tmp_path)
    assert code == 0 and "maneuver-map" in out
    code, out, _ = run_main(["plan", "--help"], capsys, monkeypatch, tmp_path)
    assert code == 0 and "--max-segments" in out and "--no-wrap" in out and "maneuver_example" in out
    code, out, _ = run_main(["maneuver-map", "--help"], capsys, monkeypatch, tmp_path)
    for opt in ("--start-deg", "--goal-q-deg", "--q1-range-deg", "--q2-range-deg", "--step-deg", "--max-segments",
                "--json", "--no-figures"):
        assert opt in out, opt


def test_maneuver_example_file_parses_to_a_maneuver_request():
    import tomllib

    from ffplan.config import example_config_text, parse_config

    m = parse_config(tomllib.loads(example_config_text("maneuver_example")), "maneuver_example.toml")
    assert m.is_maneuver and m.max_segments == 8 and m.wrap and m.T is None and m.limits is None
    assert np.allclose(m.q_range, np.radians([[-170, 170], [-170, 170]]), atol=1e-15)
    # the paper's file stays a single plan: max_segments defaults to 1
    assert not parse_config(tomllib.loads(example_config_text()), "paper_example.toml").is_maneuver


def test_figures_mark_segments_only_for_maneuvers(params, paper_plan):
    import ffplan
    from ffplan import figures

    assert figures.segment_marks(paper_plan) is None
    traj = paper_plan.sample(np.linspace(0, paper_plan.T, 51))
    assert "joint_angles.png" not in figures.figure_makers(params, paper_plan, traj)
    man = ffplan.plan_maneuver(params, np.radians([10, 40, 45]), np.radians([60, 90, 95]),
                               q_range=np.radians([[-170, 170], [-170, 170]]))
    t, w = figures.segment_marks(man)
    assert t[0] == 0 and t[-1] == pytest.approx(man.T) and len(t) == len(w) == len(man.segments) + 1
    makers = figures.figure_makers(params, man, man.sample(np.linspace(0, man.T, 201)))
    assert "joint_angles.png" in makers
    fig = makers["fig3_angles.png"]()
    # one dashed vertical line per inner junction on the time plot
    inner = [ln for ln in fig.axes[0].lines if len(set(ln.get_xdata())) == 1 and ln.get_xdata()[0] > 0
             and ln.get_xdata()[0] < man.T]
    assert len(inner) == len(man.segments) - 1
    import matplotlib.pyplot as plt

    plt.close("all")


def test_maneuver_map_progress_bar_on_a_terminal(capsys, monkeypatch, tmp_path):
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    monkeypatch.setattr("sys.stderr", tty)
    code, out, _ = run_main(["maneuver-map", "--step-deg", "60", "--no-figures", "--out", "o"], capsys, monkeypatch,
                            tmp_path)
    assert code == 0 and "segments needed" in out
    assert "maneuver-map" in tty.getvalue()  # the tqdm bar's description
