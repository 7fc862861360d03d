"""Shared fixtures of the Python tests (run against the installed ffplan package)."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ffplan

DEG = np.pi / 180.0
THETA_IN = np.array([10.0, 40.0, 45.0]) * DEG  # Section IV
THETA_FIN = np.array([-45.0, 60.0, 70.0]) * DEG
T = 10.0


@pytest.fixture(scope="session")
def params():
    return ffplan.SystemParams.paper_example()


@pytest.fixture(scope="session")
def paper_plan(params):
    return ffplan.plan(params, THETA_IN, THETA_FIN, T, 1.0)


def _cli_env():
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    env.pop("PYTHONPATH", None)
    return env


def run_cli(args, cwd, console_script=False, timeout=120):
    """Runs the CLI as a user would: `python -m ffplan ...` or the `ffplan` console script."""
    if console_script:
        exe = Path(sys.executable).parent / "ffplan"
        cmd = [str(exe), *args]
    else:
        cmd = [sys.executable, "-m", "ffplan", *args]
    return subprocess.run(cmd, cwd=cwd, env=_cli_env(), capture_output=True, text=True, timeout=timeout)


# Appendix A (Eq. A1) and Eq. 22 written out here, independently of the library, for the tests.
def appendix_a(p):
    m0, m1, m2 = p.m
    I0, I1, I2 = p.I
    _, l1, l2 = p.l
    r0, r1, _ = p.r
    M = m0 + m1 + m2
    return dict(
        d00=I0 + m0 * (m1 + m2) / M * r0**2,
        d11=I1 + m0 * m1 / M * l1**2 + m1 * m2 / M * r1**2 + m0 * m2 / M * (l1 + r1) ** 2,
        d22=I2 + m2 * (m0 + m1) / M * l2**2,
        k01=m0 * r0 / M * (l1 * (m1 + m2) + r1 * m2),
        k02=m0 * m2 / M * r0 * l2,
        k12=m2 * l2 / M * (m1 * r1 + m0 * (l1 + r1)),
    )


def alpha_eq22(p):
    """alpha_0..alpha_3 of Eq. 22 (CM mount): 0d00 = I0, 0d11, 0d22 and the cos(q2) coupling k12."""
    a = appendix_a(p)
    return np.array([a["d00"], a["d11"], a["d22"], a["k12"]])

