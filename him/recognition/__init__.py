"""The recogniser: trials cut from recordings, their features and fusion (Eq. 25–26), the classifier,
and model files."""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him.recognition.checks import EMG_LIMIT_UV, check_labels
    from him.recognition.classifiers import SVM_CLASSIFIERS, classifier_for
    from him.recognition.features import (
        MODALITIES,
        TRIAL_SOURCES,
        KinectFrame,
        TrialData,
        TrialFeatures,
        TrialSet,
        check_modality,
        emg_trial_features,
        frame_kinect_vector,
        kinect_trial_features,
        trials_from_recording,
        window_matrix,
    )
    from him.recognition.model_file import (
        MODEL_FORMAT,
        MODEL_FORMAT_VERSION,
        MODEL_TYPES,
        check_output_file,
        load_model,
        save_model,
    )
    from him.recognition.recognizer import MODES, Recognizer
    from him.recognition.thresholds import AUTO_EPS
    from him.recognition.trials import recording_unit, segment_recording

__all__ = [
    "AUTO_EPS",
    "EMG_LIMIT_UV",
    "MODALITIES",
    "MODEL_FORMAT",
    "MODEL_FORMAT_VERSION",
    "MODEL_TYPES",
    "MODES",
    "SVM_CLASSIFIERS",
    "TRIAL_SOURCES",
    "KinectFrame",
    "Recognizer",
    "TrialData",
    "TrialFeatures",
    "TrialSet",
    "check_labels",
    "check_modality",
    "check_output_file",
    "classifier_for",
    "emg_trial_features",
    "frame_kinect_vector",
    "kinect_trial_features",
    "load_model",
    "recording_unit",
    "save_model",
    "segment_recording",
    "trials_from_recording",
    "window_matrix",
]

__getattr__, __dir__ = attach(__name__, __file__)
