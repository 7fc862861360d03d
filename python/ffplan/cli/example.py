"""``ffplan example``: the paper's Section IV example (summary, Figs. 2-6, GIF, trajectory files)."""
from __future__ import annotations

import argparse

from ..config import paper_example
from . import format as fmt
from .args import EPILOG, add_outputs
from .common import prepare_outputs
from .plan import run_maneuver


def register(sub) -> None:
    ex = sub.add_parser("example", help="the paper's Section IV example (Table 1; 10,40,45 deg -> -45,60,70 deg)",
                        description=fmt.wrap("Plan, check and draw the example of Section IV of the paper: Table 1 "
                        "parameters, theta from (10, 40, 45) deg to (-45, 60, 70) deg in T = 10 s with b4 = 1."),
                        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_outputs(ex, trajectory=True)
    ex.set_defaults(run=run)


def run(args) -> int:
    out = prepare_outputs(args)
    return run_maneuver(paper_example(), out, args, title="paper example (Section IV, Table 1)")
