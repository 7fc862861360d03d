"""The argument parser's shared parts: the parser class (one ``error:`` line, exit 2, negative numbers in any float
notation), the number and folder types and the output options."""
from __future__ import annotations

import argparse
import datetime as _dt
import math
import re
import sys
from pathlib import Path

from .common import EXIT_USAGE, Fail

EPILOG = """\
units: degrees in maneuver files and printed summaries (keys say _deg), seconds, SI;
       the CSV, JSON, YAML and AEM outputs use radians and seconds (README: "Output files").
outputs (in --out, default ./ffplan-out/; each written to a temporary file, then renamed):
  fig2_motion.png .. fig6_tau1_upper_arm.png   figures after the paper's Figs. 2-6 (matplotlib, pillow)
  motion.gif                                   animation of the maneuver
  trajectory.csv, trajectory.json              the sampled trajectory (column units in the names)
  joint_trajectory.yaml                        the arm joints as a ROS 2 trajectory_msgs/JointTrajectory
  attitude.aem                                 the spacecraft attitude as a CCSDS AEM (quaternions about z)
  joint_angles.png                             (a maneuver) q1, q2 with their ranges, waypoints marked
  reach_map.png, reach_map.csv                 (reach) feasible (theta0_fin, b4) of the quartic u(w)
  maneuver_map.png, maneuver_map.csv           (maneuver-map) segments needed for every final attitude
  sensitivity.png                              (sensitivity) final errors vs parameter error
shipped maneuver files (ffplan config-example NAME > NAME.toml):
  paper_example.toml   the paper's Section IV example (Table 1, arm on the spacecraft CM, r0 = 0)
  offset_mount.toml    the same maneuver with the arm mounted r0 = 0.5 m from the spacecraft CM: the
                       general transform (w = arg Z); the analytic planner refuses this goal and the
                       numeric planner makes the plan ([planner] method = "auto")
  limits_example.toml  the paper's path under [limits] (torque, rate, q1 range) in the shortest quintic time;
                       [timing] law = "time_optimal" or "smooth" re-times the path instead
  maneuver_example.toml  10 -> 150 deg with the arm back in its pose: a maneuver of several segments
                       ([maneuver] max_segments = 8) within joint ranges, waypoints listed
figures need matplotlib and pillow: pip install 'ffplan[plot]' (or pass --no-figures)
exit codes: 0 ok; 1 a numerical failure or an output that cannot be written; 2 bad usage, option or value
            (in a file or an option); 3 the goal cannot be planned (infeasible); 130 interrupted
"""

# A negative number in any float notation ("-1e300", "-.5", "-1E+3", "-inf", "-nan"), so that argparse takes
# "--b4-min -1e300" as an option and its value (the number types then refuse what is not finite).
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

#: set by main: whether the command line asked for --json (argparse errors then print a JSON error object)
JSON_ERRORS = {"on": False}


class Parser(argparse.ArgumentParser):
    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):  # one line, exit 2 (argparse's convention)
        if JSON_ERRORS["on"]:
            from . import print_json_error

            print_json_error(Fail(message, EXIT_USAGE))
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"error: {message}\n")


def int_in(lo: int, hi: int, what: str = ""):
    """argparse type: an integer in lo..hi."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if n < lo or n > hi:
            raise argparse.ArgumentTypeError(f"{what}must be in {lo}..{hi}, got {n}")
        return n

    return parse


def number(opt: str, positive: bool = False):
    """argparse type: a finite real number (any float notation, e.g. -1e300); with positive, > 0 too."""
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        if positive and not x > 0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
        return x

    parse.__name__ = opt
    return parse


def finite_range(lo: float, hi: float, what: str) -> tuple[float, float]:
    """lo < hi with a width (and twice it, for padding) that is a finite double; Fail (exit 2) otherwise."""
    if not lo < hi:
        raise Fail(f"{what}: the lower bound must be below the upper one, got {lo:g} and {hi:g}", EXIT_USAGE)
    if not math.isfinite(2.0 * (hi - lo)):
        raise Fail(f"{what}: the range {lo:g} .. {hi:g} is too wide: its width must stay below 8e307 (a double "
                   "overflows beyond 1.8e308)", EXIT_USAGE)
    return lo, hi


def out_dir(text: str) -> Path:
    """argparse type of --out: a folder name (not empty)."""
    if text.strip() == "":
        raise argparse.ArgumentTypeError("must name a folder, got an empty name (use --out . for the current folder)")
    return Path(text)


def epoch(text: str) -> _dt.datetime:
    """argparse type of --epoch: an ISO 8601 UTC time (YYYY-MM-DDThh:mm:ss[.ffffff][Z])."""
    t = text[:-1] if text.endswith(("Z", "z")) else text
    try:
        e = _dt.datetime.fromisoformat(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an ISO 8601 UTC time like 2030-01-01T00:00:00, got {text!r}") \
            from None
    if e.tzinfo is not None:
        e = e.astimezone(_dt.timezone.utc).replace(tzinfo=None)
    return e


samples = int_in(2, 1_000_000)


def add_out(p, what: str = "output folder") -> None:
    p.add_argument("--out", metavar="DIR", type=out_dir, default=Path("ffplan-out"),
                   help=f"{what} (default: ./ffplan-out); existing files of the same names are replaced (said on "
                        "stderr), symbolic links there are refused")
    p.add_argument("--json", action="store_true",
                   help="print a machine-readable JSON summary instead of text (a JSON error object on failure)")
    p.add_argument("--no-figures", action="store_true",
                   help="draw no figures (needs neither matplotlib nor pillow)")


def add_outputs(p, trajectory: bool = False) -> None:
    """--out, --json, --no-figures; with trajectory also --samples, --no-gif, --rate, --epoch."""
    add_out(p, "output folder for figures, GIF, CSV, JSON, YAML and AEM" if trajectory else "output folder")
    if trajectory:
        p.add_argument("--samples", metavar="N", type=samples, default=501,
                       help="number of uniform time samples of the figures and (without --rate) of the trajectory "
                            "files (default: 501)")
        p.add_argument("--rate", metavar="HZ", type=number("--rate", positive=True), default=None,
                       help="write the trajectory files at this control rate instead: t = 0, 1/HZ, 2/HZ, ..., and "
                            "the last sample exactly at T")
        p.add_argument("--epoch", metavar="UTC", type=epoch, default=None,
                       help="UTC time of t = 0 in attitude.aem (ISO 8601; default: 2000-01-01T12:00:00, J2000)")
        p.add_argument("--no-gif", action="store_true", help="skip the animated GIF (faster)")
