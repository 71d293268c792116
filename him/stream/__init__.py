"""Live streams: sources of chunked samples (replayed recordings, LSL inlets) and the LSL outlet.

* :class:`Source`, :class:`Chunk`, :class:`Frame` — the contract every live source follows.
* :class:`ReplaySource` — a recording replayed as a device would deliver it.
* :class:`LSLSource` — an EMG stream (and its markers) read from the Lab Streaming Layer.
* :class:`LSLOutlet`, :func:`publish_recording` — a recording published on LSL.
* :class:`OnlineRecognizer`, :class:`Decision` — motion decisions from a stream, window by window.
* :class:`MarkerTrack`, :func:`parse_marker`, :func:`marker_for_label` — labels from event markers.

LSL needs the optional ``pylsl`` (``pip install "him-skill-transfer[lsl]"``); it is imported only when
an LSL stream is opened.
"""

from typing import TYPE_CHECKING

from him._lazy import attach

if TYPE_CHECKING:  # imported on first use at run time: see him._lazy
    from him.stream._pylsl import LSL_EXTRA_HINT, DependencyNotInstalledError
    from him.stream.lsl import LSLSource
    from him.stream.lsl_outlet import (
        MARKER_SUFFIX,
        LSLOutlet,
        PublishResult,
        marker_stream_name,
        publish_recording,
    )
    from him.stream.markers import REST_MARKER, MarkerTrack, marker_for_label, parse_marker
    from him.stream.online import DECISION_KINDS, Decision, OnlineRecognizer
    from him.stream.replay import CHUNK_S_RANGE, ReplaySource
    from him.stream.source import UNITS, Chunk, Frame, Source, StreamClosedError

__all__ = [
    "CHUNK_S_RANGE",
    "DECISION_KINDS",
    "LSL_EXTRA_HINT",
    "MARKER_SUFFIX",
    "REST_MARKER",
    "UNITS",
    "Chunk",
    "Decision",
    "DependencyNotInstalledError",
    "Frame",
    "LSLOutlet",
    "LSLSource",
    "MarkerTrack",
    "OnlineRecognizer",
    "PublishResult",
    "ReplaySource",
    "Source",
    "StreamClosedError",
    "marker_for_label",
    "marker_stream_name",
    "parse_marker",
    "publish_recording",
]

__getattr__, __dir__ = attach(__name__, __file__)
