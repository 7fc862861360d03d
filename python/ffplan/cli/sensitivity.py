"""``ffplan sensitivity``: final errors of the feed-forward torques when the real parameters differ (CVODE)."""
from __future__ import annotations

import argparse
from pathlib import Path

from .. import _core
from ..analysis import sensitivity
from . import format as fmt
from .args import EPILOG, add_out
from .common import EXIT_OK, core_failure, maneuver, plan_maneuver, prepare_outputs, progress
from .plan import time_law


def register(sub) -> None:
    sp = sub.add_parser("sensitivity", help="final errors of the feed-forward plan under parameter errors",
                        description=fmt.wrap("Plan the maneuver (default: the paper's example), apply its feed-forward "
                        "torques (Eq. 1) to systems whose m0, I0, m2 or I2 differ by +-1 %, +-5 %, +-10 % from the "
                        "planning values, integrate with CVODE (Eq. 1 + Eq. 3), and print the final attitude and "
                        "joint errors (deg); sensitivity.png plots them."),
                        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    sp.add_argument("--config", metavar="FILE.toml", type=Path, help="maneuver file (default: the paper's example)")
    add_out(sp)
    sp.set_defaults(run=run)


def run(args) -> int:
    out = prepare_outputs(args)
    m, title = maneuver(args)
    pl = time_law(m, plan_maneuver(m))  # with [timing] law time_optimal / smooth, the re-timed path
    names, fractions = ("m0", "I0", "m2", "I2"), (-0.1, -0.05, -0.01, 0.01, 0.05, 0.1)
    recs = []
    try:
        with progress(len(names) * len(fractions), "sensitivity: simulations") as bar:
            for n in names:  # one parameter at a time, for the progress bar
                recs += sensitivity(m.params, pl, fractions=fractions, names=[n])
                bar.update(len(fractions))
    except _core.FfplanError as e:
        raise core_failure(m, e, "the simulation") from None
    doc = {
        "ffplan_version": _core.__version__,
        "source": m.source,
        "method": "feed-forward torques of the plan (Eq. 1, planning parameters) applied to a system with one "
                  "parameter scaled by (1 + fraction); SUNDIALS CVODE on Eq. 1 + Eq. 3, rtol 1e-10",
        "input": {"theta_in_deg": fmt.deg(m.theta_in).tolist(), "theta_fin_deg": fmt.deg(m.theta_fin).tolist(),
                  "T_s": pl.T, "b4": m.b4},
        "records": [{"name": r.name, "fraction": r.fraction,
                     "final_attitude_error_deg": float(fmt.deg(r.final_attitude_error)),
                     "final_joint_error_deg": float(fmt.deg(r.final_joint_error))} for r in recs],
    }
    files = []
    if not args.no_figures:
        from ..figures import sensitivity_figure  # matplotlib only when drawing

        fig = sensitivity_figure(recs, title_extra=f"T = {pl.T:g} s, b4 = {fmt.b4_text(m.b4)}")
        files.append(out.save_figure("sensitivity.png", fig, dpi=130))
    fmt.report(doc, files, args.json, lambda: fmt.print_sensitivity(doc, title, files, out.path))
    out.report_replaced()
    return EXIT_OK
