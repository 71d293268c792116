"""him: human in-hand motion recognition from sEMG and Kinect, after Symmetry 2022, 14, 2093.

The recognition library. It depends on numpy, scipy, scikit-learn, OpenCV and h5py only, never on
the simulator, so it serves real recordings on machines without MuJoCo.
"""

from typing import TYPE_CHECKING

from him._lazy import attach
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

if TYPE_CHECKING:  # these load scikit-learn, skops and matplotlib: imported on first use (see him._lazy),
    # so that `import him` (and the `him` command) starts quickly
    from him.classify import (
        CLASSIFIER_NAMES,
        ADAGClassifier,
        DAGClassifier,
        FuzzyCMeansClassifier,
        make_classifier,
        make_knn,
        make_ovo,
        make_ovr,
    )
    from him.errors import NotFittedYetError
    from him.evaluation.experiment import ExperimentConfig, run_experiment
    from him.evaluation.report import write_report
    from him.recognition.features import TrialData, trials_from_recording
    from him.recognition.recognizer import Recognizer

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

__getattr__, __dir__ = attach(__name__, __file__)
