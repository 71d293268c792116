"""him: human in-hand motion recognition from sEMG and Kinect, after Symmetry 2022, 14, 2093.

The recognition library. It depends on numpy, scipy, scikit-learn, OpenCV and h5py only, never on
the simulator, so it serves real recordings on machines without MuJoCo.
"""

from him._version import __version__
from him.errors import (
    DataFormatError,
    HimError,
    InvalidInputError,
    ModelCompatibilityError,
    SimulationError,
)
from him.joints import CANONICAL_JOINTS, JOINT_RANGES, PALM_SITE, TIP_SITES
from him.motions import FINGERS, MOTION_NAMES, MOTIONS, REST_LABEL, Motion, get_motion

# The estimators, the recogniser, the experiment and NotFittedYetError load scikit-learn, skops and
# matplotlib: they are
# imported when first used (PEP 562), so that `import him` (and the `him` command) starts quickly.
_LAZY: dict[str, str] = {
    "NotFittedYetError": "him.errors",
    "CLASSIFIER_NAMES": "him.classify",
    "ADAGClassifier": "him.classify",
    "DAGClassifier": "him.classify",
    "FuzzyCMeansClassifier": "him.classify",
    "make_classifier": "him.classify",
    "make_knn": "him.classify",
    "make_ovo": "him.classify",
    "make_ovr": "him.classify",
    "ExperimentConfig": "him.evaluation.experiment",
    "run_experiment": "him.evaluation.experiment",
    "write_report": "him.evaluation.report",
    "TrialData": "him.recognition.features",
    "trials_from_recording": "him.recognition.features",
    "Recognizer": "him.recognition.recognizer",
}
_SUBPACKAGES = ("classify", "cli", "data", "depth", "emg", "evaluation", "recognition", "stream")


def __getattr__(name: str) -> object:
    import importlib

    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    if name in _SUBPACKAGES:
        return importlib.import_module(f"him.{name}")
    raise AttributeError(f"module 'him' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | set(_SUBPACKAGES))


__all__ = [
    "CANONICAL_JOINTS",
    "CLASSIFIER_NAMES",
    "FINGERS",
    "JOINT_RANGES",
    "MOTIONS",
    "MOTION_NAMES",
    "PALM_SITE",
    "REST_LABEL",
    "TIP_SITES",
    "ADAGClassifier",
    "DAGClassifier",
    "DataFormatError",
    "ExperimentConfig",
    "FuzzyCMeansClassifier",
    "HimError",
    "InvalidInputError",
    "ModelCompatibilityError",
    "Motion",
    "NotFittedYetError",
    "Recognizer",
    "SimulationError",
    "TrialData",
    "__version__",
    "get_motion",
    "make_classifier",
    "make_knn",
    "make_ovo",
    "make_ovr",
    "run_experiment",
    "trials_from_recording",
    "write_report",
]
