"""The ``ffplan`` command line (also ``python -m ffplan``): one module per command.

Commands (modules of this package):
  example         the paper's Section IV example: summary, Figs. 2-6, GIF, trajectory files  (example.py)
  plan            the same for a maneuver file (TOML; see ``ffplan config-example``); any mount point r0  (plan.py);
                  [maneuver] max_segments > 1: a maneuver of several rest-to-rest segments  (maneuver.py)
  reach           exact reachable final attitudes and b4 ranges (Eqs. 27, 31), map of (theta0_fin, b4);
                  for r0 > 0 the general-mount sets  (reach.py)
  maneuver-map    segments needed for every final attitude (maneuvers of several segments, CM mount)  (maneuver_map.py)
  sensitivity     final errors of the feed-forward torques when the real parameters differ (CVODE)  (sensitivity.py)
  config-example  print a shipped example maneuver file (paper_example, offset_mount)  (config_example.py)

Shared: args.py (parser, option types), common.py (exit codes by error category, safe output files, progress),
format.py (report documents and text). Exit codes: 0 success; 1 a numerical failure or an output that cannot be
written; 2 bad usage, option or value; 3 the goal cannot be planned (infeasible); 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from .. import _core
from ..config import ConfigError
from ..campaign import cli as campaign_cli
from . import config_example, example, maneuver_map, plan, reach, sensitivity
from . import format as fmt
from .args import EPILOG, JSON_ERRORS, Parser
from .common import EXIT_INTERRUPTED, EXIT_RUNTIME, EXIT_USAGE, Fail, core_failure

__all__ = ["main", "build_parser"]

COMMANDS = (example, plan, reach, maneuver_map, sensitivity, config_example, campaign_cli)


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(
        prog="ffplan",
        description=fmt.wrap("Configuration planning for planar free-floating space robots (Papadopoulos & Nanos): "
        "plan a rest-to-rest maneuver of a spacecraft with a 2-link arm so that spacecraft attitude and arm "
        "reach a goal together, check it with CVODE, and draw the paper's Figs. 2-6."),
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--version", action="version", version=f"ffplan {_core.__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return ap


def print_json_error(e: Fail) -> None:
    """The JSON error object of --json on stdout: {"error", "code", "category", "exit_code"}."""
    print(json.dumps({"error": str(e), "code": e.error_code, "category": e.category, "exit_code": e.exit_code},
                     indent=1))


def _fail(e: Fail, as_json: bool) -> int:
    if as_json:
        print_json_error(e)
    print(f"error: {e}", file=sys.stderr)
    return e.exit_code


def main(argv: list[str] | None = None) -> int:
    args_list = sys.argv[1:] if argv is None else list(argv)
    as_json = "--json" in args_list
    JSON_ERRORS["on"] = as_json
    ap = build_parser()
    args = ap.parse_args(args_list)
    if args.command is None:
        ap.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return args.run(args)
    except ConfigError as e:
        return _fail(Fail(str(e), EXIT_USAGE, error_code=getattr(e, "error_code", None),
                          category=getattr(e, "category", None) or "Input"), as_json)
    except Fail as e:
        return _fail(e, as_json)
    except _core.FfplanError as e:  # a core call that no command wrapped: still one line, exit code by category
        return _fail(core_failure(None, e, "the computation"), as_json)
    except KeyboardInterrupt:
        return _fail(Fail("interrupted", EXIT_INTERRUPTED, category="Interrupted"), as_json)
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_RUNTIME


if __name__ == "__main__":
    sys.exit(main())
