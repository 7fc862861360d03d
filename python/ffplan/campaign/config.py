"""Campaign files (TOML): a maneuver file (``ffplan config-example``) plus [campaign] and [dispersion].

Layout (see ``ffplan/data/montecarlo_example.toml``)::

    [params] [start] [goal] [timing] [shape] [planner]   # the maneuver, as in every ffplan maneuver file
    [campaign]
    runs = 1000           # number of dispersed simulations (>= 1)
    seed = 0              # master seed (>= 0): run i uses SeedSequence(seed).spawn(...)[i]
    n_out = 101           # optional: output times per simulation (the peak tracking error is sampled there)
    full_model = false    # optional: also integrate the full three-body model
    [dispersion]          # name = [distribution, width] or [distribution, width, "absolute"]
    m0 = ["normal", 0.01]                 # masses, inertias, lengths: relative (1 %) unless "absolute" (SI)
    r0 = ["uniform", 0.005, "absolute"]   # m
    theta0_in_deg = ["normal", 0.1]       # initial attitude / joint errors: degrees (theta0_in_deg, q1_in_deg, q2_in_deg)

Errors are ConfigError (a ValueError): one line naming the file and the field.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ..config import MAX_CONFIG_BYTES, ConfigError, Maneuver, parse_config
from .dispersion import ANGLE_KEYS, KEYS, parse_dispersion

__all__ = ["CampaignConfig", "load_campaign", "parse_campaign", "example_text"]

_CAMPAIGN_KEYS = {"runs": (int, 1, None), "seed": (int, 0, 0), "n_out": (int, 2, 101), "full_model": (bool, None, False)}
_FILE_KEYS = tuple(k + "_deg" if k in ANGLE_KEYS else k for k in KEYS)


@dataclass(frozen=True)
class CampaignConfig:
    """A checked campaign file: the maneuver, the campaign options and the dispersion (angles in rad)."""

    maneuver: Maneuver
    runs: int
    seed: int
    n_out: int
    full_model: bool
    dispersion: dict


def _campaign_table(t, pre: str) -> dict:
    if not isinstance(t, dict):
        raise ConfigError(f"{pre}[campaign] must be a table")
    for k in t:
        if k not in _CAMPAIGN_KEYS:
            raise ConfigError(f"{pre}unknown key [campaign] {k} (expected: {', '.join(_CAMPAIGN_KEYS)})")
    out = {}
    for k, (kind, low, default) in _CAMPAIGN_KEYS.items():
        if k not in t:
            if default is None:
                raise ConfigError(f"{pre}missing [campaign] {k}")
            out[k] = default
            continue
        v = t[k]
        if kind is bool:
            if not isinstance(v, bool):
                raise ConfigError(f"{pre}[campaign] {k} must be true or false, got {v!r}")
        elif isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ConfigError(f"{pre}[campaign] {k} must be an integer >= {low}, got {v!r}")
        out[k] = v
    return out


def _dispersion_table(t, pre: str) -> dict:
    if not isinstance(t, dict):
        raise ConfigError(f"{pre}[dispersion] must be a table")
    out = {}
    for k, spec in t.items():
        if k in ANGLE_KEYS:
            raise ConfigError(f"{pre}[dispersion] {k}: angles are in degrees in files: write {k}_deg")
        if k not in _FILE_KEYS:
            raise ConfigError(f"{pre}unknown key [dispersion] {k} (expected: {', '.join(_FILE_KEYS)})")
        if k.endswith("_deg"):
            if isinstance(spec, list) and len(spec) >= 2 and isinstance(spec[1], (int, float)) and \
                    not isinstance(spec[1], bool):
                spec = [spec[0], math.radians(spec[1]), *spec[2:]]
            k = k[: -len("_deg")]
        out[k] = tuple(spec) if isinstance(spec, list) else spec
    return out


def parse_campaign(data: dict, source: str = "<campaign>") -> CampaignConfig:
    """Checks a parsed campaign file (dict). ConfigError naming the field; the dispersion is checked against the
    maneuver's parameters (non-physical ranges, unknown distributions) here, before any work."""
    pre = f"{source}: "
    data = dict(data)
    camp = data.pop("campaign", None)
    disp = data.pop("dispersion", None)
    try:
        maneuver = parse_config(data, source)
    except ConfigError as e:
        if "unknown section" in str(e):
            raise ConfigError(f"{e} (or [campaign], [dispersion])") from None
        raise
    if camp is None:
        raise ConfigError(f"{pre}missing [campaign] section (with runs, seed)")
    if disp is None:
        raise ConfigError(f"{pre}missing [dispersion] section (name = [distribution, width], e.g. "
                          "I0 = [\"normal\", 0.01])")
    c = _campaign_table(camp, pre)
    d = _dispersion_table(disp, pre)
    try:
        parse_dispersion(d, maneuver.params)
    except ValueError as e:
        raise ConfigError(f"{pre}{e}") from None
    return CampaignConfig(maneuver, c["runs"], c["seed"], c["n_out"], c["full_model"], d)


def load_campaign(path: str | Path) -> CampaignConfig:
    """Reads and checks a campaign file; ConfigError (one line) otherwise."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_CONFIG_BYTES + 1)
    except OSError as e:
        raise ConfigError(f"cannot read {path}: {e.strerror or e}") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_CONFIG_BYTES // 1024} KiB; a campaign file is a few hundred bytes")
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {e.start})") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    return parse_campaign(data, str(path))


def example_text() -> str:
    """The shipped example campaign file (data/montecarlo_example.toml)."""
    return resources.files("ffplan").joinpath("data/montecarlo_example.toml").read_text(encoding="utf-8")
