"""ffplan.campaign in this process (client='serial'): seeding, physics of the runs, failures, bad input, resume,
tables and figures, the atlas and the campaign CLI. The Dask cluster tests are in test_campaign_dask.py."""
import math
import statistics
import sys

import numpy as np
import pytest

import ffplan

pd = pytest.importorskip("pandas")
from ffplan import campaign  # noqa: E402
from ffplan.campaign import cli as campaign_cli  # noqa: E402
from ffplan.campaign import config as campaign_config  # noqa: E402
from ffplan.campaign import figures as campaign_figures  # noqa: E402

from conftest import THETA_FIN, THETA_IN, T  # noqa: E402

FAST = dict(client="serial", n_out=5, progress=False)
# The documented slot order of the draws, written out here (not imported): m, I, l, r by index, then the angles.
SLOTS = ["m0", "m1", "m2", "I0", "I1", "I2", "l0", "l1", "l2", "r0", "r1", "r2", "theta0_in", "q1_in", "q2_in"]


def draws(seed, n):
    """z, u of every run, from SeedSequence(seed).spawn(n) (the rule the docs state), independently of the code."""
    out = []
    for child in np.random.SeedSequence(seed).spawn(n):
        rng = np.random.default_rng(child)
        out.append((rng.standard_normal(15), rng.uniform(-1, 1, 15)))
    return out


def test_samples_follow_the_stated_seeding_rule(params, paper_plan):
    disp = {"I0": ("normal", 0.02), "m2": ("uniform", 0.05), "l1": ("normal", 0.01, "absolute")}
    r = campaign.monte_carlo(params, paper_plan, 12, disp, seed=7, **FAST)
    for i, (z, u) in enumerate(draws(7, 12)):
        row = r.table.iloc[i]
        assert row["run"] == i
        assert row["I0"] == params.I[0] * (1 + 0.02 * z[SLOTS.index("I0")])
        assert row["m2"] == params.m[2] * (1 + 0.05 * u[SLOTS.index("m2")])
        assert row["l1"] == params.l[1] + 0.01 * z[SLOTS.index("l1")]


def test_attitude_error_obeys_the_cm_mount_identity(params, paper_plan):
    # r0 = 0: I0 theta0_ddot = -tau_1, so theta0(T) - theta0_in = (I0_plan / I0_true)(theta0_fin - theta0_in)
    # whatever the arm's parameters (README); the arm's m2 moves the joints only.
    r = campaign.monte_carlo(params, paper_plan, 25, {"I0": ("normal", 0.03), "m2": ("normal", 0.05)}, **FAST)
    t = r.table
    assert (t["status"] == "ok").all()
    expected = (params.I[0] / t["I0"] - 1.0) * (THETA_FIN[0] - THETA_IN[0])
    np.testing.assert_allclose(t["final_theta0_offset"], expected, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(t["final_attitude_error"], np.abs(t["final_theta0_offset"]))
    assert t["final_joint_error"].max() > 1e-3  # the joints miss: m2 and I0 errors both move them
    assert r.most_influential("final_theta0_offset") == "I0"


def test_a_row_is_the_simulation_of_its_sampled_system(params, paper_plan):
    r = campaign.monte_carlo(params, paper_plan, 3, {"m1": ("uniform", 0.1), "I2": ("normal", 0.05)}, **FAST)
    row = r.table.iloc[2]
    true = ffplan.SystemParams([params.m[0], row["m1"], params.m[2]], [params.I[0], params.I[1], row["I2"]],
                               params.l, params.r)
    sim = ffplan.simulate(params, paper_plan, true_params=true, n_out=5, full_model=False)
    th = sim.theta[-1]
    assert row["final_attitude_error"] == sim.final_attitude_error
    assert row["peak_tracking_error"] == sim.max_tracking_error
    assert row["final_q2_offset"] == (th[2] - th[1]) - (THETA_FIN[2] - THETA_FIN[1])
    assert row["final_joint_error"] == max(abs(row["final_q1_offset"]), abs(row["final_q2_offset"]))


def test_non_physical_samples_are_failed_rows_not_dropped(params, paper_plan):
    sigma, n = 0.33, 40  # m1 (1 + 0.33 z) <= 0 for z < -3.03: rare, so find a seed where it happens early
    seed = next(s for s in range(2000) if any(z[SLOTS.index("m1")] < -1 / sigma for z, _ in draws(s, n)))
    bad = [i for i, (z, _) in enumerate(draws(seed, n)) if z[SLOTS.index("m1")] < -1 / sigma]
    r = campaign.monte_carlo(params, paper_plan, n, {"m1": ("normal", sigma)}, seed=seed, **FAST)
    t = r.table
    assert len(t) == n and list(t["run"]) == list(range(n))
    assert list(t.index[t["status"] == "failed"]) == bad
    for i in bad:
        assert t.loc[i, "code"] == "MassNotPositive" and "m1" in t.loc[i, "reason"]
        assert t.loc[i, "m1"] <= 0 and math.isnan(t.loc[i, "final_attitude_error"])
    assert r.summary.attrs["n_failed"] == len(bad) and r.summary.attrs["n_ok"] == n - len(bad)


def test_summary_statistics(params, paper_plan):
    r = campaign.monte_carlo(params, paper_plan, 30, {"I0": ("uniform", 0.05)}, seed=3, **FAST)
    v = sorted(r.table["final_attitude_error"])
    s = r.summary.loc["final_attitude_error"]
    assert s["mean"] == pytest.approx(statistics.fmean(v), rel=1e-12)
    assert s["sigma"] == pytest.approx(statistics.stdev(v), rel=1e-12)
    k = 0.997 * (len(v) - 1)  # linear interpolation between order statistics
    assert s["p99.7"] == pytest.approx(v[int(k)] + (k - int(k)) * (v[int(k) + 1] - v[int(k)]), rel=1e-12)
    assert s["max"] == v[-1]


def test_chunking_does_not_change_the_table(params, paper_plan):
    disp = {"I0": ("normal", 0.01), "m2": ("normal", 0.02)}
    a = campaign.monte_carlo(params, paper_plan, 23, disp, seed=5, chunk_size=4, **FAST)
    b = campaign.monte_carlo(params, paper_plan, 23, disp, seed=5, chunk_size=23, **FAST)
    assert a.stats["chunks_run"] == 6 and b.stats["chunks_run"] == 1
    pd.testing.assert_frame_equal(a.table, b.table, check_exact=True)


def test_resume_skips_finished_chunks(params, paper_plan, tmp_path):
    disp = {"I0": ("normal", 0.01)}
    out = tmp_path / "mc"
    full = campaign.monte_carlo(params, paper_plan, 30, disp, seed=2, out=out, chunk_size=10, **FAST)
    chunks = sorted((out / "chunks").glob("runs-*.npz"))
    assert [c.name for c in chunks] == [f"runs-{a:09d}-{a + 10:09d}.npz" for a in (0, 10, 20)]
    chunks[1].unlink()  # as if interrupted before this chunk finished
    with np.load(chunks[0]) as z:  # mark a finished chunk: if it were recomputed the mark would vanish
        cols = {k: z[k] for k in z.files}
    cols["steps"] = cols["steps"] + 1000
    np.savez(chunks[0], **cols)
    again = campaign.monte_carlo(params, paper_plan, 30, disp, seed=2, out=out, chunk_size=10, **FAST)
    assert again.stats["runs_resumed"] == 20 and again.stats["chunks_run"] == 1
    assert (again.table["steps"][:10] == full.table["steps"][:10] + 1000).all()
    pd.testing.assert_frame_equal(again.table.iloc[10:], full.table.iloc[10:], check_exact=True)
    # more runs later: only the new ones are computed; another seed in the same folder is refused
    more = campaign.monte_carlo(params, paper_plan, 35, disp, seed=2, out=out, **FAST)
    assert more.stats["runs_resumed"] == 30 and len(more.table) == 35
    with pytest.raises(ValueError, match="holds another campaign.*seed"):
        campaign.monte_carlo(params, paper_plan, 30, disp, seed=3, out=out, **FAST)


@pytest.mark.parametrize("disp, match", [
    ({"m0": ("gauss", 0.01)}, r"dispersion\['m0'\].*unknown distribution 'gauss'"),
    ({"I0": ("normal", -0.1)}, r"dispersion\['I0'\].*sigma must be finite and >= 0, got -0.1"),
    ({"m9": ("normal", 0.1)}, r"unknown name 'm9'"),
    ({"m0": ("uniform", 1.0)}, r"dispersion\['m0'\].*non-physical.*m0 = 0 kg"),
    ({"I1": ("normal", 0.4)}, r"dispersion\['I1'\].*non-physical within its 3-sigma range"),
    ({"r0": ("normal", 0.01)}, r"nominal r0 is 0.*absolute"),
    ({"r0": ("normal", 0.01, "absolute")}, r"dispersion\['r0'\].*non-physical.*r0 .* must be >= 0"),
    ({"l1": ("normal", 0.01, "sideways")}, r"third entry must be 'relative' or 'absolute'"),
    ({"q1_in": ("normal", 0.01, "relative")}, r"initial angle errors are absolute"),
    ({"m0": "normal"}, r"expected \(distribution, width\)"),
])
def test_bad_dispersions_are_one_value_error_before_any_work(params, paper_plan, tmp_path, disp, match):
    out = tmp_path / "never"
    with pytest.raises(ValueError, match=match):
        campaign.monte_carlo(params, paper_plan, 10, disp, out=out, **FAST)
    assert not out.exists()


def test_other_bad_input(params, paper_plan, tmp_path):
    ok = {"I0": ("normal", 0.01)}
    cases = [
        (dict(n=0), "n must be an integer >= 1"),
        (dict(seed=-1), "seed must be an integer >= 0"),
        (dict(torque_noise=0.01), "torque_noise"),
        (dict(client="tcp://127.0.0.1:9", connect_timeout=0.5), r"scheduler 'tcp://127.0.0.1:9': cannot connect"),
        (dict(client=42), "client must be"),
        (dict(params=ffplan.SystemParams([41, 4, 3], params.I, params.l, params.r)), "plan.params"),
    ]
    for kw, match in cases:
        args = dict(params=params, plan=paper_plan, n=10, dispersion=ok, out=tmp_path / "never", **FAST)
        args.update(kw)
        with pytest.raises(ValueError, match=match):
            campaign.monte_carlo(**args)
        assert not (tmp_path / "never").exists()


def test_initial_state_errors(params, paper_plan):
    # r0 = 0: I0 theta0_ddot = -tau_1 whatever the arm does, so from rest at any start the attitude moves by the
    # plan's theta0_fin - theta0_in: the initial attitude error carries over unchanged, joint errors do not touch it
    disp = {"theta0_in": ("normal", 1e-2), "q1_in": ("uniform", 0.02), "q2_in": ("normal", 0.01)}
    r = campaign.monte_carlo(params, paper_plan, 6, disp, seed=4, **FAST)
    t = r.table
    assert (t["status"] == "ok").all()
    z, u = zip(*draws(4, 6))
    np.testing.assert_array_equal(t["theta0_in"], THETA_IN[0] + 1e-2 * np.array(z)[:, SLOTS.index("theta0_in")])
    np.testing.assert_allclose(t["q1_in"], THETA_IN[1] - THETA_IN[0] + 0.02 * np.array(u)[:, SLOTS.index("q1_in")],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(t["final_theta0_offset"], t["theta0_in"] - THETA_IN[0], rtol=0, atol=1e-7)
    assert t["final_joint_error"].min() > 1e-4  # the joints do not recover from a start error open loop
    row = t.iloc[5]
    th0, q1, q2 = row["theta0_in"], row["q1_in"], row["q2_in"]
    sim = ffplan.simulate(params, paper_plan, n_out=5, full_model=False, theta_start=[th0, th0 + q1, th0 + q1 + q2])
    assert row["final_attitude_error"] == sim.final_attitude_error


def test_tables_and_figures(params, paper_plan, tmp_path, monkeypatch):
    r = campaign.monte_carlo(params, paper_plan, 20, {"I0": ("normal", 0.01), "m2": ("uniform", 0.05)}, **FAST)
    csv = r.write_table(tmp_path / "t.csv")
    back = pd.read_csv(csv, keep_default_na=False)
    for c in ("final_attitude_error", "I0", "m2", "peak_tracking_error"):
        np.testing.assert_array_equal(back[c].to_numpy(), r.table[c].to_numpy())
    if campaign_figures.has_parquet():
        pq = r.write_table(tmp_path)
        assert pq.name == "montecarlo.parquet"
        pd.testing.assert_frame_equal(pd.read_parquet(pq), r.table, check_exact=True)
    summary = pd.read_csv(r.write_summary(tmp_path), index_col=0)
    assert summary.loc["final_attitude_error", "mean"] == pytest.approx(r.summary.loc["final_attitude_error", "mean"])
    pytest.importorskip("matplotlib")
    paths = r.write_figures(tmp_path / "fig")
    assert [p.name for p in paths] == ["histograms.png", "scatter.png"]
    assert all(p.stat().st_size > 10000 for p in paths)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match="need matplotlib"):
        r.write_figures(tmp_path / "fig2")


# --- atlas ----------------------------------------------------------------------------------------------
def test_atlas_cells_are_reachable_attitudes_of_the_designed_system(params):
    xs, ys = [3.0, 6.0], [0.5, 1.0, 2.0]
    a = campaign.atlas(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], ("m0/(m1+m2)", xs), ("l1/l2", ys),
                       client="serial", progress=False)
    t = a.table
    assert len(t) == 6 and (t["status"] == "ok").all()
    for _, row in t.iterrows():
        m, l = params.m.copy(), params.l.copy()
        m[0] = row["x"] * (m[1] + m[2])
        l[1] = row["y"] * l[2]
        R = ffplan.reachable_attitudes(ffplan.SystemParams(m, params.I, l, params.r), THETA_IN, THETA_FIN[1],
                                       THETA_FIN[2])
        assert (row["lo"], row["hi"]) == (R.lo, R.hi)
    assert a.grid("width").shape == (3, 2)
    # the nominal system (m0/(m1+m2) = 40/7, l1/l2 = 1) is not on the grid; a finer one brackets the README's
    # (-85.93, -43.05) deg between its neighbours in m0: lo and hi move monotonically with m0 here
    b = campaign.atlas(params, THETA_IN, THETA_FIN[1], THETA_FIN[2], ("m0", [39.0, 41.0]), ("l1/l2", [1.0]),
                       client="serial", progress=False)
    lo, hi = np.rad2deg(b.table["lo"]), np.rad2deg(b.table["hi"])
    assert min(lo) < -85.93 < max(lo) and min(hi) < -43.05 < max(hi)


def test_atlas_bad_input_and_failed_cells(params, tmp_path):
    args = (params, THETA_IN, THETA_FIN[1], THETA_FIN[2])
    with pytest.raises(ValueError, match="x: unknown design parameter 'mass'"):
        campaign.atlas(*args, ("mass", [1]), ("l1", [1]), client="serial")
    with pytest.raises(ValueError, match=r"y: I0 = -1 makes I0 non-physical"):
        campaign.atlas(*args, ("m0", [10]), ("I0", [1, -1]), client="serial")
    with pytest.raises(ValueError, match="both set l1"):
        campaign.atlas(*args, ("l1", [1]), ("l1/l2", [1]), client="serial")
    with pytest.raises(ValueError, match="degree"):
        campaign.atlas(*args, ("m0", [10]), ("l1", [1]), degree=3, client="serial")
    # each value alone is valid (l1 = 1.5e6 x 0.5 m = 750 km <= 1e6 m); together with l2 = 2 m, l1 = 3e6 m is not:
    # that cell is a failed row with the core's reason, the other one is computed (it reaches nothing useful)
    t = campaign.atlas(*args, ("l2", [0.5, 2.0]), ("l1/l2", [1.5e6]), client="serial", progress=False).table
    assert len(t) == 2 and t.loc[0, "status"] in ("ok", "empty") and t.loc[1, "status"] == "failed"
    assert t.loc[1, "code"] == "ParamOutOfRange" and "l1" in t.loc[1, "reason"] and math.isnan(t.loc[1, "lo"])


# --- CLI (through its own entry, python -m ffplan.campaign) ----------------------------------------------
def test_cli_montecarlo_and_atlas(tmp_path, capsys):
    assert campaign_cli.main(["montecarlo", "--example-config"]) == 0
    text = capsys.readouterr().out
    assert text == campaign_config.example_text() and "[dispersion]" in text
    cfg = tmp_path / "mc.toml"
    text = text.replace("runs = 1000", "runs = 12")
    cfg.write_text(text)
    rc = campaign_cli.main(["montecarlo", "--config", str(cfg), "--scheduler", "serial", "--out", str(tmp_path / "o"),
                            "--n-out", "5"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "final_attitude_error" in out.out and "12 runs" in out.out
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {"campaign.json", "summary.csv", "histograms.png", "scatter.png"} <= names
    assert names & {"montecarlo.parquet", "montecarlo.csv"}
    rc = campaign_cli.main(["atlas", "--x", "m0/(m1+m2)", "2", "10", "3", "--y", "l1/l2", "0.5", "2", "2",
                            "--scheduler", "serial", "--out", str(tmp_path / "a")])
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert (tmp_path / "a" / "atlas.png").exists() and "6 cells" in out.out


def test_cli_errors_are_one_line(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(campaign_config.example_text().replace('I0 = ["normal", 0.01]', 'I0 = ["normal", -0.01]'))
    assert campaign_cli.main(["montecarlo", "--config", str(cfg), "--scheduler", "serial"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "I0" in err and "-0.01" in err
    cfg.write_text(campaign_config.example_text().replace("[dispersion]", "[dispersions]"))
    assert campaign_cli.main(["montecarlo", "--config", str(cfg)]) == 2
    assert "unknown section [dispersions]" in capsys.readouterr().err
    assert campaign_cli.main(["atlas", "--x", "m0", "1", "2", "x", "--y", "l1", "1", "2", "2"]) == 2
    assert "--x" in capsys.readouterr().err
    assert campaign_cli.main(["montecarlo"]) == 2
    assert "needs --config" in capsys.readouterr().err


def test_progress_bar_only_on_request_or_a_terminal(params, paper_plan, capsys):
    pytest.importorskip("tqdm")
    disp = {"I0": ("normal", 0.01)}
    campaign.monte_carlo(params, paper_plan, 8, disp, client="serial", n_out=5)  # stderr is not a terminal here
    assert capsys.readouterr().err == ""
    campaign.monte_carlo(params, paper_plan, 8, disp, client="serial", n_out=5, progress=True)
    assert "8/8" in capsys.readouterr().err


def test_offset_mount_plans_and_r0_dispersion(params):
    po = ffplan.SystemParams(params.m, params.I, params.l, [0.5, 0.5, 0.5])
    gp = ffplan.plan(po, THETA_IN, THETA_FIN, T)  # a GeneralPlan (numeric fallback for this goal)
    r = campaign.monte_carlo(po, gp, 4, {"r0": ("normal", 0.01, "absolute"), "I0": ("normal", 0.01)}, **FAST)
    row = r.table.iloc[3]
    true = ffplan.SystemParams(params.m, [row["I0"], *params.I[1:]], params.l, [row["r0"], 0.5, 0.5])
    sim = ffplan.simulate(po, gp, true_params=true, n_out=5, full_model=False)
    assert row["final_attitude_error"] == sim.final_attitude_error and row["status"] == "ok"


def test_what_travels_to_workers_pickles_to_the_same_plan(params, paper_plan):
    import pickle

    from ffplan.campaign.montecarlo import portable_plan

    po = ffplan.SystemParams(params.m, params.I, params.l, [0.5, 0.5, 0.5])
    for pl in (paper_plan, ffplan.plan(params, THETA_IN, THETA_FIN, T, b4=None, degree=5),
               ffplan.plan(po, THETA_IN, THETA_FIN, T)):
        back = pickle.loads(pickle.dumps(portable_plan(pl)))
        assert type(back) is type(pl)
        t = np.linspace(0, T, 33)
        np.testing.assert_array_equal(back.sample(t).tau, pl.sample(t).tau)


def test_the_default_engine_runs_short_campaigns_here():
    from ffplan.campaign.engine import Engine

    for workers, seconds in ((1, 1e6), (2, 3.0), (8, 2.2)):  # a cluster would save less than its 2 s start-up
        with Engine(None, n_workers=workers) as eng:
            eng.open(seconds)
            assert eng.serial and eng.mode == "serial"


def test_csv_when_pyarrow_is_missing(params, paper_plan, tmp_path, monkeypatch):
    r = campaign.monte_carlo(params, paper_plan, 6, {"I0": ("normal", 0.01)}, **FAST)
    monkeypatch.setattr(campaign_figures, "has_parquet", lambda: False)  # as without pyarrow (pandas keeps it)
    path = r.write_table(tmp_path)
    assert path.name == "montecarlo.csv"
    with pytest.raises(ImportError, match="Parquet needs pyarrow"):
        r.write_table(tmp_path / "t.parquet")
    monkeypatch.undo()
    np.testing.assert_array_equal(pd.read_csv(path)["I0"].to_numpy(), r.table["I0"].to_numpy())
