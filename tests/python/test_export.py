"""Exports (ffplan.export, ffplan plan --rate): each file is read back and compared with Plan.sample."""
import csv
import datetime as dt
import io
import json
import math

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import ffplan
from ffplan import export
from conftest import DEG, THETA_FIN, THETA_IN, run_cli


@pytest.fixture(scope="module")
def plans():
    p = ffplan.SystemParams.paper_example()
    po = ffplan.SystemParams(p.m, p.I, p.l, [0.5, 0.5, 0.5])  # r0 > 0: the numeric fallback makes this plan
    return [ffplan.plan(p, THETA_IN, THETA_FIN, 10.0, 1.0), ffplan.plan(po, THETA_IN, THETA_FIN, 7.3)]


@settings(max_examples=200, deadline=None)
@given(T=st.floats(1e-3, 1e3), hz=st.floats(0.05, 2e3))
def test_rate_times_step_and_last_sample(T, hz):
    if T * hz > 2e5:
        return
    t = export.rate_times(T, hz)
    assert t[0] == 0.0 and t[-1] == T  # exactly T
    d = np.diff(t)
    assert np.all(d > 0)
    # the grid k / hz below T (less a rounding tolerance), then T: every step 1/hz, the last one at most that
    grid = np.arange(int(T * hz) + 3) / hz
    expect = np.append(grid[grid < T - 1e-9 / hz], T)
    assert len(t) == len(expect)
    np.testing.assert_allclose(t, expect, rtol=0, atol=1e-12 * max(1.0, T))
    assert d[-1] <= 1 / hz * (1 + 1e-9)


@pytest.mark.parametrize("hz", [0, -1, float("nan"), float("inf"), "10", True, 1e12])
def test_rate_times_refuses_bad_rates(hz):
    with pytest.raises(ValueError, match="hz"):
        export.rate_times(10.0, hz)


def test_sample_at_rate_is_plan_sample_at_the_rate_times(plans):
    for pl in plans:
        tr = export.sample_at_rate(pl, 100.0)
        assert len(tr.t) == int(round(pl.T * 100)) + 1 or tr.t[-1] == pl.T
        assert tr.t[-1] == pl.T and tr.t[1] == pytest.approx(0.01, abs=1e-15)
        ref = pl.sample(np.arange(len(tr.t) - 1) / 100.0)
        np.testing.assert_array_equal(tr.theta[:-1], ref.theta)
        np.testing.assert_allclose(tr.theta[-1], pl.theta_fin, atol=1e-9)


def _read_csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array(rows[1:], dtype=float)


def test_csv_round_trip_with_units(plans):
    for pl in plans:
        tr = export.sample_at_rate(pl, 33.0)
        header, body = _read_csv(export.csv_text(tr))
        assert header == [c.name for c in export.CSV_COLUMNS]
        assert all(h == "h" or h.rsplit("_", 1)[-1] in ("s", "rad", "Nm", "kgm2rad", "kgm2", "s2") for h in header)
        col = {h: body[:, i] for i, h in enumerate(header)}
        np.testing.assert_array_equal(col["t_s"], tr.t)  # 17 significant digits: the same doubles
        for j in range(3):
            np.testing.assert_array_equal(col[f"theta{j}_rad"], tr.theta[:, j])
            np.testing.assert_array_equal(col[f"theta{j}_dot_rad_s"], tr.theta_dot[:, j])
            np.testing.assert_array_equal(col[f"theta{j}_ddot_rad_s2"], tr.theta_ddot[:, j])
        # the README's definitions, computed here from the absolute angles
        np.testing.assert_allclose(col["q1_rad"], tr.theta[:, 1] - tr.theta[:, 0], atol=1e-12)
        np.testing.assert_allclose(col["q2_rad"], tr.theta[:, 2] - tr.theta[:, 1], atol=1e-12)
        np.testing.assert_allclose(col["q1_dot_rad_s"], tr.theta_dot[:, 1] - tr.theta_dot[:, 0], atol=1e-12)
        np.testing.assert_allclose(col["q2_ddot_rad_s2"], tr.theta_ddot[:, 2] - tr.theta_ddot[:, 1], atol=1e-11)
        np.testing.assert_array_equal(col["tau1_Nm"], tr.tau[:, 0])
        np.testing.assert_array_equal(col["tau2_Nm"], tr.tau[:, 1])
        for k in ("u", "v", "w", "h"):
            name = [h for h in header if h == k or h.startswith(k + "_")][0]
            np.testing.assert_array_equal(col[name], getattr(tr, k))


def test_ros_joint_trajectory_round_trip(plans):
    for pl in plans:
        tr = export.sample_at_rate(pl, 50.0)
        doc = yaml.safe_load(export.ros_joint_trajectory_yaml(tr))
        assert doc["joint_names"] == ["joint1", "joint2"]
        assert doc["header"]["stamp"] == {"sec": 0, "nanosec": 0}
        pts = doc["points"]
        assert len(pts) == len(tr.t)
        for i, pt in enumerate(pts):
            assert set(pt) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
            tfs = pt["time_from_start"]
            assert isinstance(tfs["sec"], int) and 0 <= tfs["nanosec"] < 10**9
            assert tfs["sec"] + tfs["nanosec"] * 1e-9 == pytest.approx(tr.t[i], abs=1e-9)
            assert pt["positions"] == pytest.approx([tr.theta[i, 1] - tr.theta[i, 0], tr.theta[i, 2] - tr.theta[i, 1]],
                                                    abs=1e-12)
            assert pt["velocities"] == list(tr.q_dot[i])
            assert pt["accelerations"] == list(tr.q_ddot[i])
            assert pt["effort"] == list(tr.tau[i])
        last = pts[-1]["time_from_start"]
        assert last["sec"] + last["nanosec"] * 1e-9 == pytest.approx(pl.T, abs=1e-9)


def parse_aem(text):
    """A small reader of CCSDS AEM 1.0 KVN with quaternion data: (header, metadata, [(epoch, q1, q2, q3, qc)])."""
    header, meta, data, section = {}, {}, [], "header"
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith("COMMENT"):
            continue
        if line in ("META_START", "META_STOP", "DATA_START", "DATA_STOP"):
            section = {"META_START": "meta", "META_STOP": "between", "DATA_START": "data", "DATA_STOP": "end"}[line]
            continue
        if section == "data":
            f = line.split()
            assert len(f) == 5, line
            data.append((dt.datetime.strptime(f[0][:26], "%Y-%m-%dT%H:%M:%S.%f"), int(f[0].split(".")[1][:9]),
                         *map(float, f[1:])))
            continue
        assert section in ("header", "meta"), (section, line)
        key, value = (s.strip() for s in line.split("=", 1))
        (header if section == "header" else meta)[key] = value
    assert section == "end"
    return header, meta, data


def test_aem_round_trip(plans):
    epoch = dt.datetime(2031, 5, 17, 23, 59, 55)
    for pl in plans:
        tr = export.sample_at_rate(pl, 10.0)
        header, meta, data = parse_aem(export.aem_text(tr, epoch=epoch))
        assert header["CCSDS_AEM_VERS"] == "1.0" and "CREATION_DATE" in header and "ORIGINATOR" in header
        for key in ("OBJECT_NAME", "OBJECT_ID", "REF_FRAME_A", "REF_FRAME_B", "ATTITUDE_DIR", "TIME_SYSTEM",
                    "START_TIME", "STOP_TIME", "ATTITUDE_TYPE", "QUATERNION_TYPE"):
            assert key in meta, key
        assert meta["ATTITUDE_TYPE"] == "QUATERNION" and meta["QUATERNION_TYPE"] == "LAST"
        assert meta["START_TIME"].startswith("2031-05-17T23:59:55.000000000")
        assert len(data) == len(tr.t)
        prev = None
        for (ep, ns, q1, q2, q3, qc), t, th in zip(data, tr.t, tr.theta[:, 0]):
            seconds = (ep.replace(microsecond=0) - epoch).total_seconds() + ns * 1e-9
            assert seconds == pytest.approx(t, abs=1e-9)
            assert q1 == 0.0 and q2 == 0.0 and q1 * q1 + q2 * q2 + q3 * q3 + qc * qc == pytest.approx(1.0, abs=1e-15)
            # the rotation about z: its angle (mod 2 pi) is theta0
            assert math.remainder(2 * math.atan2(q3, qc) - th, 2 * math.pi) == pytest.approx(0.0, abs=1e-14)
            if prev is not None:  # continuous: no sign flips between neighbouring samples
                assert prev[0] * q3 + prev[1] * qc > 0
            prev = (q3, qc)
        assert seconds == pytest.approx(pl.T, abs=1e-9)


def test_cli_rate_writes_every_export(tmp_path):
    res = run_cli(["example", "--rate", "7", "--no-figures", "--json", "--epoch", "2030-01-01T00:00:00Z"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = tmp_path / "ffplan-out"
    p = ffplan.SystemParams.paper_example()
    pl = ffplan.plan(p, THETA_IN, THETA_FIN, 10.0, 1.0)
    t_expect = np.append(np.arange(70) / 7.0, 10.0)  # 0, 1/7, ..., 69/7, then T
    header, body = _read_csv((out / "trajectory.csv").read_text())
    np.testing.assert_allclose(body[:, 0], t_expect, rtol=0, atol=1e-15)
    ref = pl.sample(t_expect)
    np.testing.assert_allclose(body[:, 1:4], ref.theta, rtol=0, atol=1e-15)
    doc = json.loads((out / "trajectory.json").read_text())
    assert doc["sampling"] == {"rate_hz": 7.0, "n": 71}
    ros = yaml.safe_load((out / "joint_trajectory.yaml").read_text())
    assert len(ros["points"]) == 71 and ros["points"][-1]["time_from_start"] == {"sec": 10, "nanosec": 0}
    _, meta, data = parse_aem((out / "attitude.aem").read_text())
    assert meta["START_TIME"] == "2030-01-01T00:00:00.000000000" and meta["STOP_TIME"] == "2030-01-01T00:00:10.000000000"
    assert 2 * math.atan2(data[-1][4], data[-1][5]) == pytest.approx(-45 * DEG, abs=1e-12)
    assert set(json.loads(res.stdout)["files"]) == {f"ffplan-out/{n}" for n in
                                                    ("trajectory.csv", "trajectory.json", "joint_trajectory.yaml",
                                                     "attitude.aem")}


@pytest.mark.parametrize("args,needle", [(["--rate", "0"], "--rate"), (["--rate", "nan"], "--rate"),
                                         (["--rate", "-3"], "--rate"), (["--rate", "1e9"], "at most"),
                                         (["--epoch", "yesterday"], "--epoch")])
def test_cli_bad_rate_or_epoch(tmp_path, args, needle):
    res = run_cli(["example", "--no-figures", *args], cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().splitlines()[-1].startswith("error: ") and needle in res.stderr
