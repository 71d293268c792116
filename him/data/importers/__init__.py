"""Importers: researchers' recordings (XDF, EDF/BDF, NinaPro .mat, CSV folders, NPZ) as recordings.

* :func:`import_recordings` reads a file or a folder into :class:`~him.data.Recording` objects (one
  per session); :func:`detect_format` recognises the format (:data:`IMPORT_FORMATS`).
* :func:`import_to_dataset` writes them as a data set (one HDF5 file per subject session and a
  manifest), all or nothing: the ``him import`` command.
* :class:`ImportOptions` holds the user's choices (rate, unit, classes, pattern, streams, subject,
  session); what every importer shares is in :mod:`.core`, :mod:`.labels` and :mod:`.quantise`.

Every imported recording carries ``attrs`` ``session``, ``class_names``, ``channel_names``,
``emg_unit`` ("uV", or "counts" when the physical unit is unknown and ``scale_uV`` is a nominal 1),
``emg_unit_source``, ``label_track`` ("cue" or "observed"), ``quantisation`` and ``provenance``
(source file, its SHA-256, the importer and its options, the version of this package).
"""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him.data.importers.core import (
        EMG_UNITS,
        LABEL_TRACKS,
        MIN_DURATION_S,
        ImportOptions,
        Provenance,
        parse_unit,
    )
    from him.data.importers.labels import REST_NAMES
    from him.data.importers.quantise import Quantised, quantise_uV
    from him.data.importers.registry import (
        FORMAT_HELP,
        IMPORT_FORMATS,
        detect_format,
        import_recordings,
        iter_recordings,
    )
    from him.data.importers.to_dataset import IMPORT_PRESET, import_to_dataset

__all__ = [
    "EMG_UNITS",
    "FORMAT_HELP",
    "IMPORT_FORMATS",
    "IMPORT_PRESET",
    "LABEL_TRACKS",
    "MIN_DURATION_S",
    "REST_NAMES",
    "ImportOptions",
    "Provenance",
    "Quantised",
    "detect_format",
    "import_recordings",
    "import_to_dataset",
    "iter_recordings",
    "parse_unit",
    "quantise_uV",
]

__getattr__, __dir__ = attach(__name__, __file__)
