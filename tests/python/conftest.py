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
