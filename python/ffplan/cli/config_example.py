"""``ffplan config-example [NAME]``: print a shipped maneuver file."""
from __future__ import annotations

import sys

from ..config import EXAMPLES, example_config_text
from . import format as fmt
from .common import EXIT_OK


def register(sub) -> None:
    ce = sub.add_parser("config-example", help="print a shipped maneuver file (redirect it to a .toml to start from)",
                        description=fmt.wrap("Print a shipped maneuver file: " + "; ".join(
                            f"{k}: {v}" for k, v in EXAMPLES.items()) + "."))
    ce.add_argument("name", nargs="?", default="paper_example", choices=list(EXAMPLES),
                    help="which file (default: paper_example; offset_mount: the arm 0.5 m from the spacecraft CM; limits_example: "
                         "[limits] and the shortest duration; maneuver_example: several segments to any attitude)")
    ce.set_defaults(run=run)


def run(args) -> int:
    sys.stdout.write(example_config_text(args.name))
    return EXIT_OK
