"""Recordings and data sets: the in-memory model, the HDF5 file format, manifests, real-data loaders.

* :class:`Recording` — one subject session (sEMG, labels, trials, RGB-D crops, joints).
* :func:`write_recording` / :func:`read_recording` / :func:`read_frames` — one HDF5 file per session.
* :class:`Dataset`, :func:`write_manifest` — a directory of sessions; :func:`check_output_dir` and
  :func:`prepare_output_dir` ready a directory for one, removing only files of ours.
* :func:`load_myo_recording`, :func:`load_asl_depth` — the real recordings in ``../shared/data/real``.
* :func:`import_recordings`, :func:`import_to_dataset` — recordings of other formats (XDF, EDF/BDF,
  NinaPro .mat, CSV folders, NPZ; :mod:`him.data.importers`) as recordings and data sets.
"""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him.data.dataset import (
        DATASET_FORMAT_NAME,
        DATASET_FORMAT_VERSION,
        MANIFEST_NAME,
        Dataset,
        Manifest,
        ManifestEntry,
        is_dataset,
        manifest_entry,
        open_dataset,
        read_manifest,
        recording_filename,
        write_manifest,
    )
    from him.data.hdf5 import COMPRESSIONS, atomic_file, write_recording
    from him.data.hdf5_read import (
        FORMAT_NAME,
        FORMAT_VERSION,
        FrameBatch,
        RecordingInfo,
        is_recording_file,
        read_frames,
        read_recording,
        read_recording_info,
    )
    from him.data.importers import (
        IMPORT_FORMATS,
        ImportOptions,
        detect_format,
        import_recordings,
        import_to_dataset,
    )
    from him.data.output_dir import check_output_dir, prepare_output_dir
    from him.data.real import (
        ASL_LETTERS,
        ASL_ROOT,
        MYO_CLASS_NAMES,
        MYO_FS_NOMINAL,
        MYO_ROOT,
        REAL_DATA_ENV,
        AslDepthFrame,
        MyoFile,
        list_myo_recordings,
        load_asl_depth,
        load_myo_recording,
        real_data_root,
    )
    from him.data.recording import RESERVED_ATTRS, TRIAL_DTYPE, Recording, Trial, make_trials

__all__ = [
    "ASL_LETTERS",
    "ASL_ROOT",
    "COMPRESSIONS",
    "DATASET_FORMAT_NAME",
    "DATASET_FORMAT_VERSION",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "IMPORT_FORMATS",
    "MANIFEST_NAME",
    "MYO_CLASS_NAMES",
    "MYO_FS_NOMINAL",
    "MYO_ROOT",
    "REAL_DATA_ENV",
    "RESERVED_ATTRS",
    "TRIAL_DTYPE",
    "AslDepthFrame",
    "Dataset",
    "FrameBatch",
    "ImportOptions",
    "Manifest",
    "ManifestEntry",
    "MyoFile",
    "Recording",
    "RecordingInfo",
    "Trial",
    "atomic_file",
    "check_output_dir",
    "detect_format",
    "import_recordings",
    "import_to_dataset",
    "is_dataset",
    "is_recording_file",
    "list_myo_recordings",
    "load_asl_depth",
    "load_myo_recording",
    "make_trials",
    "manifest_entry",
    "open_dataset",
    "prepare_output_dir",
    "read_frames",
    "read_manifest",
    "read_recording",
    "read_recording_info",
    "real_data_root",
    "recording_filename",
    "write_manifest",
    "write_recording",
]

__getattr__, __dir__ = attach(__name__, __file__)
