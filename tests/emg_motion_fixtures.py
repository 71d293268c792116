"""Stand-in demonstrator for the sEMG tests: the trajectory maker of ``benchmarks/bench_emg_synth.py``.

The benchmark file is the one place that defines the ten stand-in motion trajectories; this helper
loads it by path (benchmarks/ is not a package) so the tests and the benchmark measure the same data.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

_PATH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_emg_synth.py"
_NAME = "bench_emg_synth"

if _NAME in sys.modules:
    _bench = sys.modules[_NAME]
else:
    _spec = importlib.util.spec_from_file_location(_NAME, _PATH)
    assert _spec is not None and _spec.loader is not None, f"cannot load {_PATH}"
    _bench = importlib.util.module_from_spec(_spec)
    sys.modules[_NAME] = _bench
    _spec.loader.exec_module(_bench)

FS_JOINTS: float = _bench.FS_JOINTS
REST_POSTURE_DEG = _bench.REST_POSTURE_DEG
motion_trajectory = _bench.motion_trajectory
trial_rms = _bench.trial_rms
svc_accuracies = _bench.svc_accuracies

__all__ = ["FS_JOINTS", "REST_POSTURE_DEG", "motion_trajectory", "svc_accuracies", "trial_rms"]
