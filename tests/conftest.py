"""Shared fixtures and settings of the test suite."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

# Many tests send a real Ctrl-C (SIGINT) to this process or to a child. A shell starts a background
# job (`pytest &` in a script) with SIGINT ignored, which Python and every child then keep: give the
# run Python's own handler back, so that those tests test the code and not the way the run was started.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parent.parent
REAL_DATA = Path(os.environ.get("HIM_REAL_DATA", ROOT.parent / "shared" / "data" / "real"))


@pytest.fixture(scope="session")
def real_data_dir() -> Path:
    """The folder of real recordings; the test is skipped when it is absent."""
    if not REAL_DATA.is_dir():
        pytest.skip(f"real recordings not found at {REAL_DATA} (set HIM_REAL_DATA to their folder)")
    return REAL_DATA
