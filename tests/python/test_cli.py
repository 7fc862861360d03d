"""The command line end to end, in temporary folders, as a user would run it."""
import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest

from conftest import DEG, run_cli

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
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
    assert header[:4] == ["t", "theta0", "theta1", "theta2"] and "tau1" in header and "tau2" in header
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
    assert {f.name for f in files} == set(FIGS) | {"trajectory.csv", "trajectory.json"}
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
    cfg.write_text(edit("r = [0.0, 0.5, 0.5]", "r = [0.3, 0.5, 0.5]"))
    res = run_cli(["plan", "--config", "far.toml"], cwd=tmp_path)
    assert_clean_failure(res, 3, "MountNotAtCM")


def test_unwritable_output_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    res = run_cli(["example", "--out", "file/sub", "--no-gif"], cwd=tmp_path)
    assert_clean_failure(res, 1, "cannot write to file/sub")
