"""Maneuver files (TOML): reading and checking, with one-line errors that name the field.

Layout (see ``ffplan config-example``)::

    [params]  m = [..3], I = [..3], l = [..3], r = [..3]     # SI units
    [start]   theta_deg = [theta0, theta1, theta2]           # degrees
    [goal]    theta_deg = [..3]
    [timing]  T_s = 10.0                                     # seconds (optional with [limits]: the shortest T)
              duration = "minimum"                           # optional, with [limits]: the same as omitting T_s
              law = "quintic"                                # optional: "quintic", "time_optimal" or "smooth"
    [shape]   b4 = 1.0                                       # optional (default 1.0)
    [planner] method = "auto"                                # optional: "auto", "analytic" or "numeric"
              min_margin = 0.0                               # optional: refuse plans with min(1 - |h|) below it
    [limits]  tau_max_Nm = [1, 1]                            # optional section: joint torque bounds, N m
              q_dot_max_deg_s = [28.6, 28.6]                 # joint-rate bounds (required with [limits])
              q_ddot_max_deg_s2 = [60, 60]                   # optional joint-acceleration bounds
              q1_range_deg = [-180, 180]                     # optional ranges of q1 = theta1 - theta0,
              q2_range_deg = [-90, 90]                       #   q2 = theta2 - theta1 (relative angles)
    [maneuver] max_segments = 4                              # optional: > 1 plans a maneuver of up to this many
               wrap = true                                   #   rest-to-rest segments (CM mount); wrap: the goal's
                                                             #   attitude modulo 360 deg (false: exactly)

With [maneuver] max_segments > 1 (``ffplan.plan_maneuver``): [timing] T_s is optional (the total; without it each
segment at the paper example's pace, or the shortest within [limits]), [limits] may hold only the joint ranges
q1_range_deg / q2_range_deg, and [shape] b4 and [planner] method = "numeric" do not apply (each segment's b4 is
chosen by the maneuver planner).

[params] r[0] is the mount point r0 (spacecraft CM to joint 1): 0 is the paper's CM mount, r0 > 0 plans
with the general transform (and, with method "auto", the numeric planner where the analytic one refuses).

Range checks of the physical parameters are the C++ core's (SystemParams validation); this module
checks presence, types, nesting and finiteness, and maps the core's field (``FfplanError.field``) back to the
file's key and value.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ._core import FfplanError, Limits, SystemParams

__all__ = ["ConfigError", "Maneuver", "load_config", "parse_config", "example_config_text", "paper_example"]

_SCHEMA: dict[str, dict[str, str]] = {
    "params": {"m": "vec3", "I": "vec3", "l": "vec3", "r": "vec3"},
    "start": {"theta_deg": "vec3"},
    "goal": {"theta_deg": "vec3"},
    "timing": {"T_s": "number", "duration": "duration", "law": "law"},
    "shape": {"b4": "number"},
    "planner": {"method": "method", "min_margin": "number"},
    "limits": {"tau_max_Nm": "pair", "q_dot_max_deg_s": "pair", "q_ddot_max_deg_s2": "pair", "q1_range_deg": "pair",
               "q2_range_deg": "pair"},
    "maneuver": {"max_segments": "segments", "wrap": "bool"},
}
_OPTIONAL_SECTIONS = {"timing", "shape", "planner", "limits", "maneuver"}  # [timing]: its T_s is checked below
_DEFAULTS = {("shape", "b4"): 1.0, ("planner", "method"): "auto", ("planner", "min_margin"): 0.0,
             ("timing", "law"): "quintic", ("maneuver", "max_segments"): 1, ("maneuver", "wrap"): True}
#: keys that may be absent (checked together after parsing)
_OPTIONAL_KEYS = {("timing", "T_s"), ("timing", "duration"), ("limits", "tau_max_Nm"), ("limits", "q_dot_max_deg_s"),
                  ("limits", "q_ddot_max_deg_s2"), ("limits", "q1_range_deg"), ("limits", "q2_range_deg")}
METHODS = ("auto", "analytic", "numeric")
#: [timing] law: the quintic of Eq. 17a, or a re-timing of its path under [limits] (ffplan.retime)
LAWS = ("quintic", "time_optimal", "smooth")
DURATIONS = ("minimum",)
#: the largest [maneuver] max_segments: the core's capacity kMaxSegments (include/ffplan/maneuver.hpp)
MAX_SEGMENTS = 8
#: [limits] key -> (ffplan.Limits argument, factor from the file's unit to SI)
_LIMIT_KEYS = {"tau_max_Nm": ("tau_max", 1.0), "q_dot_max_deg_s": ("q_dot_max", math.pi / 180),
               "q_ddot_max_deg_s2": ("q_ddot_max", math.pi / 180), "q1_range_deg": ("q_range", math.pi / 180),
               "q2_range_deg": ("q_range", math.pi / 180)}


class ConfigError(ValueError):
    """A maneuver file cannot be used; the message is one line naming the file and the field.

    ``error_code`` is the core's ErrorCode name when the core refused a value (else None)."""

    def __init__(self, msg: str, error_code: str | None = None):
        super().__init__(msg)
        self.error_code = error_code
        self.category = "Input"


@dataclass(frozen=True)
class Maneuver:
    """A checked maneuver: the system, start and goal (rad), duration (s), b4, the planner method and the smallest
    margin min(1 - |h|) a plan may have (0: any)."""

    params: SystemParams
    theta_in: np.ndarray
    theta_fin: np.ndarray
    T: float | None  # None: the shortest duration within the limits
    b4: float
    source: str = "<built-in>"
    method: str = "auto"
    min_margin: float = 0.0
    #: the [limits] table as an ffplan.Limits (None: no limits) and the [timing] law
    limits: Limits | None = None
    law: str = "quintic"
    #: [maneuver]: the most rest-to-rest segments (1: the single plan of the paper) and whether the goal's attitude
    #: counts modulo 2 pi; q_range: the [limits] joint ranges, rad, ((lo, hi) or None, (lo, hi) or None) or None
    max_segments: int = 1
    wrap: bool = True
    q_range: tuple | None = None
    #: the file's values by (section, key), as written (degrees), for error messages
    values: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def is_maneuver(self) -> bool:
        """Whether this file asks for a maneuver of several segments ([maneuver] max_segments > 1)."""
        return self.max_segments > 1

    def describe_field(self, core_field: str | None) -> str | None:
        """The file's key and value of a core field name (``FfplanError.field``: "m1", "T", "theta_fin", ...),
        e.g. "[params] m[1] = -4"; None when the core names no field."""
        return describe_field(self.values, core_field)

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


def _choice(choices):
    def parse(x, where: str) -> str:
        if not isinstance(x, str) or x not in choices:
            raise ConfigError(f"{where} must be {'one of ' if len(choices) > 1 else ''}"
                              f"{', '.join(repr(c) for c in choices)}, got {_fmt(x)}")
        return x

    return parse


def _segments(x, where: str) -> int:
    if isinstance(x, bool) or not isinstance(x, int):
        raise ConfigError(f"{where} must be an integer (1 to {MAX_SEGMENTS}), got {_fmt(x)}")
    if not 1 <= x <= MAX_SEGMENTS:
        raise ConfigError(f"{where} must be between 1 and {MAX_SEGMENTS} (the core's capacity), got {x}")
    return int(x)


def _bool(x, where: str) -> bool:
    if not isinstance(x, bool):
        raise ConfigError(f"{where} must be true or false, got {_fmt(x)}")
    return x


def _pair(x, where: str) -> list[float]:
    if not isinstance(x, list):
        raise ConfigError(f"{where} must be an array of 2 numbers (joint 1, joint 2 or low, high), got {_fmt(x)}")
    if len(x) != 2:
        raise ConfigError(f"{where} must have 2 entries, got {len(x)}")
    return [_number(v, f"{where}[{i}]") for i, v in enumerate(x)]


def _limits_args(values: dict) -> dict:
    """ffplan.Limits keyword arguments (SI) of [limits] values (file key -> the file's numbers, or absent)."""
    v = {k: values.get(k) for k in _LIMIT_KEYS}
    si = {k: None if x is None else [f * y for y in x] for k, x in v.items() for f in [_LIMIT_KEYS[k][1]]}
    rng = None if si["q1_range_deg"] is None and si["q2_range_deg"] is None else (si["q1_range_deg"], si["q2_range_deg"])
    return {"tau_max": si["tau_max_Nm"], "q_dot_max": si["q_dot_max_deg_s"], "q_ddot_max": si["q_ddot_max_deg_s2"],
            "q_range": rng}


#: values the core's Limits accepts for every key, to try one key of the file at a time
_LIMIT_PROBE = {"tau_max_Nm": [1.0, 1.0], "q_dot_max_deg_s": [1.0, 1.0]}


def _make_limits(vals: dict, pre: str) -> Limits:
    """The core's Limits of the file's [limits] values; a refusal names the key (and entry) with its value."""
    given = {k: vals[("limits", k)] for k in _LIMIT_KEYS if ("limits", k) in vals}
    try:
        return Limits(**_limits_args(given))
    except FfplanError as whole:
        for key in _LIMIT_KEYS:  # the core checks; find the key (and the entry) it refuses, one at a time
            value = given.get(key)
            if value is None:
                continue
            tries = [(f"[limits] {key} = {_fmt_list(value)}", value)]
            if not key.endswith("_range_deg"):  # bounds are checked per joint, ranges as a (low, high) pair
                tries = [(f"[limits] {key}[{i}] = {value[i]:g}", [value[i] if j == i else 1.0 for j in range(2)])
                         for i in range(2)]
            for where, v in tries:
                try:
                    Limits(**_limits_args({**_LIMIT_PROBE, key: v}))
                except FfplanError as e:
                    raise ConfigError(f"{pre}{where}: {e}", str(e.code)) from None
        raise ConfigError(f"{pre}[limits]: {whole}", str(whole.code)) from None


def _fmt_list(x) -> str:
    return "[" + ", ".join(f"{v:g}" for v in x) + "]"


def _vec3(x, where: str) -> list[float]:
    if not isinstance(x, list):
        raise ConfigError(f"{where} must be an array of 3 numbers, got {_fmt(x)}")
    if len(x) != 3:
        raise ConfigError(f"{where} must have 3 entries, got {len(x)}")
    return [_number(v, f"{where}[{i}]") for i, v in enumerate(x)]


# core field name (FfplanError.field) -> the file's (section, key); an index may follow ("m1", "theta_fin[0]")
_CORE_FIELDS = {"m": ("params", "m"), "I": ("params", "I"), "l": ("params", "l"), "r": ("params", "r"),
                "theta_in": ("start", "theta_deg"), "start": ("start", "theta_deg"),
                "theta_fin": ("goal", "theta_deg"), "goal": ("goal", "theta_deg"),
                "T": ("timing", "T_s"), "T_s": ("timing", "T_s"), "b4": ("shape", "b4"),
                "method": ("planner", "method")}
_FIELD_NAME = re.compile(r"^([A-Za-z_]+?)_?\[?([0-9]*)\]?$")


def describe_field(values: dict, core_field: str | None) -> str | None:
    """ "[section] key[i] = value" for a core field name; None when there is none."""
    if not core_field:
        return None
    hit = _FIELD_NAME.match(str(core_field))
    if str(core_field) in _CORE_FIELDS or not hit:
        name, idx = str(core_field), ""
    else:
        name, idx = hit.group(1), hit.group(2)
    if name not in _CORE_FIELDS:
        return f"{core_field}"
    sec, key = _CORE_FIELDS[name]
    where = f"[{sec}] {key}"
    value = values.get((sec, key))
    if idx != "":
        i = int(idx)
        where += f"[{i}]"
        value = value[i] if isinstance(value, list) and i < len(value) else None
    return where if value is None else f"{where} = {_fmt(value) if not isinstance(value, float) else f'{value:g}'}"


#: arrays nested deeper than this are refused before the TOML parser sees them (a maneuver file needs 1)
MAX_NESTING = 4


def check_nesting(text: str, source: str) -> None:
    """Refuses arrays or inline tables nested deeper than MAX_NESTING, naming the key, before any recursive
    parsing (tomllib recurses once per level). A small scanner of TOML: strings and comments are skipped,
    brackets counted inside values only (table headers are not values)."""
    depth, in_value, key_start, section, key = 0, False, 0, None, None
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c in "\"'":
            q3 = text[i:i + 3]
            if q3 in ('"""', "'''"):
                end = text.find(q3, i + 3)
                i = n if end < 0 else end + 3
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if (c == '"' and text[j] == "\\") else 1
            i = j + 1
            continue
        if c == "#":
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        if not in_value:
            if c == "=":
                key, in_value = text[key_start:i].strip(), True
            elif c == "[" and text[key_start:i].strip() == "":  # a table header [x] or [[x]]
                end = text.find("\n", i)
                end = n if end < 0 else end
                section = text[i:end].split("#", 1)[0].strip().strip("[]").strip()
                i, key_start = end, end
                continue
            elif c == "\n":
                key_start = i + 1
        else:
            if c in "[{":
                depth += 1
                if depth > MAX_NESTING:
                    where = f"[{section}] {key}" if section else f"{key}"
                    raise ConfigError(f"{source}: {where}: arrays nested more than {MAX_NESTING} deep (a maneuver file "
                                      "has arrays of numbers)")
            elif c in "]}":
                depth = max(0, depth - 1)
            elif c == "\n" and depth == 0:
                in_value, key_start = False, i + 1
        i += 1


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
                if (sec, key) in _OPTIONAL_KEYS:
                    continue
                raise ConfigError(f"{pre}missing {where}")
            try:
                parse = {"vec3": _vec3, "number": _number, "method": _method, "pair": _pair,
                         "duration": _choice(DURATIONS), "law": _choice(LAWS), "segments": _segments,
                         "bool": _bool}[kind]
                vals[(sec, key)] = parse(table[key], where)
            except ConfigError as e:
                raise ConfigError(pre + str(e)) from None
    p = {k: vals[("params", k)] for k in ("m", "I", "l", "r")}
    if vals[("planner", "method")] == "numeric" and "b4" in (data.get("shape") or {}):
        raise ConfigError(f"{pre}[shape] b4 = {vals[('shape', 'b4')]:g} does not apply to [planner] method = "
                          "\"numeric\" (b4 shapes u(w) of the analytic planner); remove it or use method \"auto\" or "
                          "\"analytic\"")
    try:
        params = SystemParams(m=p["m"], I=p["I"], l=p["l"], r=p["r"])
    except FfplanError as e:  # the core's range check names the field ("m1") and the file has its value
        where = describe_field(vals, e.field)
        raise ConfigError(f"{pre}{where or '[params]'}: {e}", str(e.code)) from None
    limits, T, law = None, vals.get(("timing", "T_s")), vals[("timing", "law")]
    n_seg = int(vals[("maneuver", "max_segments")])
    q_range = None
    if n_seg > 1:
        _check_maneuver(data, vals, p, pre)
    if "limits" in data:
        bounds = [key for key in ("tau_max_Nm", "q_dot_max_deg_s") if ("limits", key) in vals]
        only_ranges = n_seg > 1 and not bounds and ("limits", "q_ddot_max_deg_s2") not in vals
        for key in ("tau_max_Nm", "q_dot_max_deg_s"):
            if ("limits", key) not in vals and not only_ranges:
                raise ConfigError(f"{pre}missing [limits] {key} (torque and rate bounds are both required with "
                                  "[limits]" + ("" if n_seg == 1 else "; a maneuver may give the joint ranges alone")
                                  + ")")
        if not only_ranges:
            limits = _make_limits(vals, pre)  # the core's checks first (its messages), then the ranges alone
        q_range = _q_range(vals, pre)
    if ("timing", "duration") in vals and T is not None:
        raise ConfigError(f"{pre}[timing] T_s = {T:g} and duration = \"minimum\" disagree: give one of them")
    if limits is None:
        need = "torque and rate bounds in [limits]" if "limits" in data else "a [limits] section"
        if ("timing", "duration") in vals:
            raise ConfigError(f"{pre}[timing] duration = \"minimum\" needs {need} (the shortest T within "
                              "which bounds?)")
        if law != "quintic":
            raise ConfigError(f"{pre}[timing] law = {law!r} needs {need} (it re-times the path under them)")
        if T is None and n_seg == 1:
            raise ConfigError(f"{pre}missing [timing] T_s (or a [limits] section and duration = \"minimum\")")
    elif law != "quintic" and T is not None:
        raise ConfigError(f"{pre}[timing] T_s = {T:g} does not apply to law = {law!r}: that law's duration is the "
                          "shortest within [limits]; remove T_s or use law = \"quintic\"")
    if law != "quintic" and p["r"][0] != 0:
        raise ConfigError(f"{pre}[timing] law = {law!r} needs [params] r[0] = 0 (re-timing takes CM-mount plans), got "
                          f"r[0] = {p['r'][0]:g}; use law = \"quintic\"")
    if T is not None and not T > 0:
        raise ConfigError(f"{pre}[timing] T_s must be > 0 s, got {T:g}")
    min_margin = vals[("planner", "min_margin")]
    if not 0 <= min_margin < 1:
        raise ConfigError(f"{pre}[planner] min_margin must be in [0, 1) (it bounds min(1 - |h|)), got {min_margin:g}")
    return Maneuver(
        params=params,
        theta_in=np.deg2rad(vals[("start", "theta_deg")]),
        theta_fin=np.deg2rad(vals[("goal", "theta_deg")]),
        T=None if T is None else float(T),
        b4=float(vals[("shape", "b4")]),
        source=source,
        method=str(vals[("planner", "method")]),
        min_margin=float(min_margin),
        limits=limits,
        law=str(law),
        max_segments=n_seg,
        wrap=bool(vals[("maneuver", "wrap")]),
        q_range=q_range,
        values=vals,
    )


def _q_range(vals: dict, pre: str) -> tuple | None:
    """The [limits] joint ranges in rad (None where a joint has none); each checked as lo < hi."""
    out = []
    for j, key in enumerate(("q1_range_deg", "q2_range_deg")):
        r = vals.get(("limits", key))
        if r is not None and not r[0] < r[1]:
            raise ConfigError(f"{pre}[limits] {key} = {_fmt_list(r)}: a range needs lo < hi (the low end below the high end)")
        out.append(None if r is None else (math.radians(r[0]), math.radians(r[1])))
    return None if out == [None, None] else tuple(out)


def _check_maneuver(data: dict, vals: dict, p: dict, pre: str) -> None:
    """What a maneuver of several segments ([maneuver] max_segments > 1) refuses: another mount than the CM, a b4 or
    the numeric planner (the maneuver planner shapes each segment itself)."""
    n = vals[("maneuver", "max_segments")]
    if p["r"][0] != 0:
        raise ConfigError(f"{pre}[maneuver] max_segments = {n} needs the arm on the spacecraft CM, [params] r[0] = 0 "
                          f"(maneuvers of several segments are planned for the CM mount only), got r[0] = "
                          f"{p['r'][0]:g}; use max_segments = 1")
    if "b4" in (data.get("shape") or {}):
        raise ConfigError(f"{pre}[shape] b4 = {vals[('shape', 'b4')]:g} does not apply to [maneuver] max_segments = {n} "
                          "(the maneuver planner chooses each segment's b4 by maximum margin); remove it")
    if vals[("planner", "method")] == "numeric":
        raise ConfigError(f"{pre}[planner] method = \"numeric\" does not apply to [maneuver] max_segments = {n} "
                          "(each segment is the paper's quartic); remove it or use \"auto\"")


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
    check_nesting(text, str(path))
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    return parse_config(data, str(path))


#: the shipped example maneuver files (``ffplan config-example NAME``)
EXAMPLES = {
    "paper_example": "the paper's Section IV example (Table 1, arm on the spacecraft CM, r0 = 0)",
    "offset_mount": "the same maneuver with the arm mounted r0 = 0.5 m from the spacecraft CM",
    "limits_example": "the paper's path under torque, rate and joint-range limits, in the shortest time",
    "maneuver_example": "any final attitude through waypoints: 10 -> 150 deg with the arm back in its pose",
}


def example_config_text(name: str = "paper_example") -> str:
    """A shipped example maneuver file (default: the paper's Section IV example; see EXAMPLES)."""
    if name not in EXAMPLES:
        raise ConfigError(f"unknown example {name!r} (expected one of {', '.join(EXAMPLES)})")
    return resources.files("ffplan").joinpath(f"data/{name}.toml").read_text(encoding="utf-8")


def paper_example() -> Maneuver:
    """The paper's Section IV example, from the shipped file."""
    return parse_config(tomllib.loads(example_config_text()), "paper_example.toml")
