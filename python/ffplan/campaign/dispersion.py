"""Dispersions of a Monte Carlo campaign: checking them, and drawing run i's sample from one master seed.

A dispersion maps a name to a distribution:

- ``"m0".."m2"``, ``"I0".."I2"``, ``"l0".."l2"``, ``"r0".."r2"`` (the SystemParams fields):
  ``("normal", sigma)`` or ``("uniform", half_width)``, relative by default (true = nominal (1 + x)),
  or with a third entry ``"absolute"`` (true = nominal + x, in kg, kg m^2 or m);
- ``"theta0_in"``, ``"q1_in"``, ``"q2_in"`` (initial attitude and joint errors): absolute, in rad.

Seeding (bit-identical whatever the workers or the chunking): run ``i`` of a campaign with master seed ``s``
uses ``numpy.random.default_rng(numpy.random.SeedSequence(s, spawn_key=(i,)))`` (the i-th child of
``SeedSequence(s).spawn``), draws ``z = standard_normal(15)`` then ``u = uniform(-1, 1, 15)``, and the name in
slot k of ``KEYS`` takes ``x = sigma z[k]`` (normal) or ``x = half_width u[k]`` (uniform). A name's sample
therefore depends on the seed, the run and its own distribution only, not on which other names are dispersed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .._core import FfplanError, SystemParams
from ..analysis import PARAM_FIELDS

__all__ = ["Distribution", "KEYS", "PARAM_KEYS", "ANGLE_KEYS", "parse_dispersion", "draw", "true_params", "fields_of"]

PARAM_KEYS = tuple(PARAM_FIELDS)  # m0 m1 m2 I0 I1 I2 l0 l1 l2 r0 r1 r2
ANGLE_KEYS = ("theta0_in", "q1_in", "q2_in")
KEYS = PARAM_KEYS + ANGLE_KEYS  #: slot order of the draws (never reorder: it fixes every campaign's samples)
DISTRIBUTIONS = ("normal", "uniform")
MODES = ("relative", "absolute")
_UNITS = {"m": "kg", "I": "kg m^2", "l": "m", "r": "m"}
#: a normal dispersion must keep its parameter physical over this many sigma (the 99.7 % range)
SIGMAS_CHECKED = 3.0


@dataclass(frozen=True)
class Distribution:
    """One dispersed name: ``kind`` 'normal' (width = sigma) or 'uniform' (width = half width), ``mode``."""

    key: str
    kind: str
    width: float
    mode: str

    @property
    def slot(self) -> int:
        return KEYS.index(self.key)

    def spec(self) -> list:
        """The canonical form, e.g. ['normal', 0.01, 'relative'] (for files and fingerprints)."""
        return [self.kind, self.width, self.mode]

    def extent(self) -> float:
        """Largest |x| checked for physical validity: SIGMAS_CHECKED sigma, or the half width."""
        return self.width * (SIGMAS_CHECKED if self.kind == "normal" else 1.0)

    def apply(self, nominal: float, x: float) -> float:
        return nominal * (1.0 + x) if self.mode == "relative" else nominal + x


def fields_of(params: SystemParams) -> dict[str, np.ndarray]:
    """Copies of the fields m, I, l, r of params (to change and pass to SystemParams(**fields))."""
    return {g: getattr(params, g).copy() for g in ("m", "I", "l", "r")}


def _fmt_spec(spec) -> str:
    return repr(tuple(spec)) if isinstance(spec, list) else repr(spec)


def _one(key: str, spec) -> Distribution:
    where = f"dispersion[{key!r}] = {_fmt_spec(spec)}"
    if isinstance(spec, (str, bytes)) or not isinstance(spec, (tuple, list)) or len(spec) not in (2, 3):
        raise ValueError(f"{where}: expected (distribution, width) or (distribution, width, 'relative'|'absolute'), "
                         "e.g. ('normal', 0.01)")
    kind, width = spec[0], spec[1]
    if kind not in DISTRIBUTIONS:
        raise ValueError(f"{where}: unknown distribution {kind!r} (expected 'normal' (sigma) or 'uniform' (half width))")
    if isinstance(width, bool) or not isinstance(width, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where}: the width must be a number, got {width!r}")
    width = float(width)
    what = "sigma" if kind == "normal" else "half width"
    if not math.isfinite(width) or width < 0:
        raise ValueError(f"{where}: {what} must be finite and >= 0, got {width:g}")
    angle = key in ANGLE_KEYS
    mode = spec[2] if len(spec) == 3 else ("absolute" if angle else "relative")
    if mode not in MODES:
        raise ValueError(f"{where}: the third entry must be 'relative' or 'absolute', got {mode!r}")
    if angle and mode != "absolute":
        raise ValueError(f"{where}: initial angle errors are absolute (rad); drop {mode!r}")
    return Distribution(key, kind, width, mode)


def _check_physical(d: Distribution, params: SystemParams) -> None:
    """The core's SystemParams validation at both ends of the checked range (ValueError naming the key)."""
    group, idx = PARAM_FIELDS[d.key]
    nominal = float(getattr(params, group)[idx])
    where = f"dispersion[{d.key!r}] = {_fmt_spec(d.spec())}"
    if d.mode == "relative" and nominal == 0.0 and d.width > 0:
        raise ValueError(f"{where}: the nominal {d.key} is 0, so a relative dispersion does nothing; give an "
                         f"absolute one in {_UNITS[group]}, e.g. ('normal', 0.01, 'absolute')")
    rng = "its 3-sigma range" if d.kind == "normal" else "its range"
    for x in (-d.extent(), d.extent()):
        fields = fields_of(params)
        fields[group][idx] = d.apply(nominal, x)
        try:
            SystemParams(**fields)
        except FfplanError as e:
            raise ValueError(f"{where} makes {d.key} non-physical within {rng} ({d.key} = {fields[group][idx]:g} "
                             f"{_UNITS[group]}): {e}") from None


def parse_dispersion(dispersion: Mapping, params: SystemParams) -> tuple[Distribution, ...]:
    """Checks a dispersion mapping; returns its Distributions in slot order. One ValueError naming the key."""
    if not isinstance(dispersion, Mapping):
        raise ValueError(f"dispersion must be a mapping of names to distributions, got {type(dispersion).__name__}")
    out = []
    for key, spec in dispersion.items():
        if key not in KEYS:
            raise ValueError(f"dispersion: unknown name {key!r} (expected one of {', '.join(KEYS)})")
        d = _one(key, spec)
        if key in PARAM_FIELDS:
            _check_physical(d, params)
        out.append(d)
    return tuple(sorted(out, key=lambda d: d.slot))


def check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    return int(seed)


def draw(dists: tuple[Distribution, ...], seed: int, run: int) -> np.ndarray:
    """x of each distribution for run ``run`` (see the module docstring for the exact rule)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(run,)))
    z = rng.standard_normal(len(KEYS))
    u = rng.uniform(-1.0, 1.0, len(KEYS))
    return np.array([d.width * (z[d.slot] if d.kind == "normal" else u[d.slot]) for d in dists])


def true_params(params: SystemParams, dists: tuple[Distribution, ...], x: np.ndarray) -> dict[str, np.ndarray]:
    """The fields m, I, l, r of the dispersed system (not yet validated: the caller builds SystemParams)."""
    fields = fields_of(params)
    for d, xi in zip(dists, x):
        if d.key in PARAM_FIELDS:
            group, idx = PARAM_FIELDS[d.key]
            fields[group][idx] = d.apply(fields[group][idx], xi)
    return fields
