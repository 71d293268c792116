"""The import formats, one line of help each.

A module without imports, so that the ``him`` command lists the formats without loading the readers.
"""

__all__ = ["FORMAT_HELP", "IMPORT_FORMATS"]

FORMAT_HELP: dict[str, str] = {
    "xdf": "XDF (LabRecorder, LSL): an EMG stream, markers as labels [pyxdf]",
    "edf": "EDF(+)/BDF(+) of amplifiers: annotations as labels [pyedflib]",
    "ninapro": "MATLAB .mat v5/v7.3, NinaPro layout (emg, restimulus, ...)",
    "csv": "a folder of CSV/TXT files, one trial each, named by --pattern",
    "npz": "NumPy .npz: emg (N, C), label (N,), optional fs, unit, ...",
    "myo": "the real-data Myo files (<hand>_hand/<id>-<session>.npz)",
}
"""One line per import format."""
IMPORT_FORMATS: tuple[str, ...] = tuple(FORMAT_HELP)
"""The names ``--format`` accepts."""
