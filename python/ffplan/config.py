"""Maneuver files (TOML): reading and checking, with one-line errors that name the field.

Layout (see ``ffplan config-example``)::

    [params]  m = [..3], I = [..3], l = [..3], r = [..3]     # SI units
    [start]   theta_deg = [theta0, theta1, theta2]           # degrees
    [goal]    theta_deg = [..3]
    [timing]  T_s = 10.0                                     # seconds
    [shape]   b4 = 1.0                                       # optional (default 1.0)
    [planner] method = "auto"                                # optional: "auto", "analytic" or "numeric"

[params] r[0] is the mount point r0 (spacecraft CM to joint 1): 0 is the paper's CM mount, r0 > 0 plans
with the general transform (and, with method "auto", the numeric planner where the analytic one refuses).

Range checks of the physical parameters are the C++ core's (SystemParams validation); this module
checks presence, types and finiteness, and maps the core's message back to the file's field.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ._core import FfplanError, SystemParams

__all__ = ["ConfigError", "Maneuver", "load_config", "parse_config", "example_config_text", "paper_example"]

_SCHEMA: dict[str, dict[str, str]] = {
    "params": {"m": "vec3", "I": "vec3", "l": "vec3", "r": "vec3"},
    "start": {"theta_deg": "vec3"},
    "goal": {"theta_deg": "vec3"},
    "timing": {"T_s": "number"},
    "shape": {"b4": "number"},
    "planner": {"method": "method"},
}
_OPTIONAL_SECTIONS = {"shape", "planner"}
_DEFAULTS = {("shape", "b4"): 1.0, ("planner", "method"): "auto"}
METHODS = ("auto", "analytic", "numeric")


class ConfigError(ValueError):
    """A maneuver file cannot be used; the message is one line naming the file and the field."""


@dataclass(frozen=True)
class Maneuver:
    """A checked maneuver: the system, start and goal (rad), duration (s), b4 and the planner method."""

    params: SystemParams
    theta_in: np.ndarray
    theta_fin: np.ndarray
    T: float
    b4: float
    source: str = "<built-in>"
    method: str = "auto"

    @property
    def theta_in_deg(self) -> np.ndarray:
        return np.rad2deg(self.theta_in)

    @property
    def theta_fin_deg(self) -> np.ndarray:
        return np.rad2deg(self.theta_fin)


def _fmt(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, str):
        return repr(x)
    if isinstance(x, dict):
        return "a table"
    if isinstance(x, list):
        return "an array"
    return str(x)


def _number(x, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ConfigError(f"{where} must be a number, got {_fmt(x)}")
    v = float(x)
    if not math.isfinite(v):
        raise ConfigError(f"{where} must be finite, got {x}")
    return v


def _method(x, where: str) -> str:
    if not isinstance(x, str) or x not in METHODS:
        raise ConfigError(f"{where} must be one of {', '.join(repr(m) for m in METHODS)}, got {_fmt(x)}")
    return x


def _vec3(x, where: str) -> list[float]:
    if not isinstance(x, list):
        raise ConfigError(f"{where} must be an array of 3 numbers, got {_fmt(x)}")
    if len(x) != 3:
        raise ConfigError(f"{where} must have 3 entries, got {len(x)}")
    return [_number(v, f"{where}[{i}]") for i, v in enumerate(x)]


_CORE_FIELD = re.compile(r"^([mIlr])([012]) ")


def parse_config(data: dict, source: str = "<config>") -> Maneuver:
    """Checks a parsed TOML document (a dict) and returns the Maneuver; ConfigError otherwise."""
    pre = f"{source}: "
    for sec in data:
        if sec not in _SCHEMA:
            raise ConfigError(f"{pre}unknown section [{sec}] (expected: {', '.join('[' + s + ']' for s in _SCHEMA)})")
    vals: dict[tuple[str, str], object] = {}
    for sec, keys in _SCHEMA.items():
        table = data.get(sec)
        if table is None:
            if sec in _OPTIONAL_SECTIONS:
                table = {}
            else:
                raise ConfigError(f"{pre}missing [{sec}] section (with {', '.join(keys)})")
        if not isinstance(table, dict):
            raise ConfigError(f"{pre}[{sec}] must be a table, got {_fmt(table)}")
        for key in table:
            if key not in keys:
                raise ConfigError(f"{pre}unknown key [{sec}] {key} (expected: {', '.join(keys)})")
        for key, kind in keys.items():
            where = f"[{sec}] {key}"
            if key not in table:
                if (sec, key) in _DEFAULTS:
                    vals[(sec, key)] = _DEFAULTS[(sec, key)]
                    continue
                raise ConfigError(f"{pre}missing {where}")
            try:
                parse = {"vec3": _vec3, "number": _number, "method": _method}[kind]
                vals[(sec, key)] = parse(table[key], where)
            except ConfigError as e:
                raise ConfigError(pre + str(e)) from None
    p = {k: vals[("params", k)] for k in ("m", "I", "l", "r")}
    try:
        params = SystemParams(m=p["m"], I=p["I"], l=p["l"], r=p["r"])
    except FfplanError as e:  # the core's range check; map "m1 (...) must be > 0" to the file's m[1]
        msg = str(e)
        hit = _CORE_FIELD.match(msg)
        if hit:
            name, idx = hit.group(1), int(hit.group(2))
            raise ConfigError(f"{pre}[params] {name}[{idx}] = {p[name][idx]:g}: {msg}") from None
        raise ConfigError(f"{pre}[params]: {msg}") from None
    T = vals[("timing", "T_s")]
    if not T > 0:
        raise ConfigError(f"{pre}[timing] T_s must be > 0 s, got {T:g}")
    return Maneuver(
        params=params,
        theta_in=np.deg2rad(vals[("start", "theta_deg")]),
        theta_fin=np.deg2rad(vals[("goal", "theta_deg")]),
        T=float(T),
        b4=float(vals[("shape", "b4")]),
        source=source,
        method=str(vals[("planner", "method")]),
    )


MAX_CONFIG_BYTES = 1 << 20  # 1 MiB


def load_config(path: str | Path) -> Maneuver:
    """Reads and checks a maneuver TOML file. Raises ConfigError (one line, naming file and field)."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_CONFIG_BYTES + 1)  # never read a huge (or endless) file whole
    except OSError as e:
        raise ConfigError(f"cannot read {path}: {e.strerror or e}") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_CONFIG_BYTES // 1024} KiB; a maneuver file is a few hundred bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    return parse_config(data, str(path))


#: the shipped example maneuver files (``ffplan config-example NAME``)
EXAMPLES = {
    "paper_example": "the paper's Section IV example (Table 1, arm on the spacecraft CM, r0 = 0)",
    "offset_mount": "the same maneuver with the arm mounted r0 = 0.5 m from the spacecraft CM",
}


def example_config_text(name: str = "paper_example") -> str:
    """A shipped example maneuver file (default: the paper's Section IV example; see EXAMPLES)."""
    if name not in EXAMPLES:
        raise ConfigError(f"unknown example {name!r} (expected one of {', '.join(EXAMPLES)})")
    return resources.files("ffplan").joinpath(f"data/{name}.toml").read_text(encoding="utf-8")


def paper_example() -> Maneuver:
    """The paper's Section IV example, from the shipped file."""
    return parse_config(tomllib.loads(example_config_text()), "paper_example.toml")
