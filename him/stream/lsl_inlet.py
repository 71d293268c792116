"""An opened LSL inlet and how a stream is found: resolve by name, the format a reconnection must keep.

:class:`LSLInlet` subscribes to a stream, caches its full info before the first pull, and keeps the
offset that maps the stream's timestamps to this machine's LSL clock (liblsl's ``time_correction()``,
estimated once when opened and refreshed from liblsl's background estimate). :func:`resolve_stream`
finds a stream by name and, when there is none, lists the visible ones; :func:`stream_format` is what a
stream must keep for :class:`~him.stream.lsl.LSLSource` to read on after a reconnection.

The functions take the ``pylsl`` module as an argument (:func:`~him.stream._pylsl.import_pylsl`);
importing this module does not import pylsl.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from him.errors import InvalidInputError

__all__ = ["LSLInlet", "resolve_stream", "stream_format"]

logger = logging.getLogger(__name__)


def resolve_stream(pylsl: Any, name: str, timeout: float, what: str) -> Any:
    """The StreamInfo of the stream called ``name``; raise listing the visible streams if absent."""
    infos = pylsl.resolve_byprop("name", name, 1, timeout)
    if not infos:
        visible = sorted({f"{i.name()} ({i.type()})" for i in pylsl.resolve_streams(min(timeout, 1.0))})
        raise InvalidInputError(
            f"no LSL {what} stream named {name!r} found within {timeout:g} s; visible streams: "
            f"{', '.join(visible) if visible else 'none'}"
        )
    if len(infos) > 1:
        logger.warning(
            "%d LSL streams are named %r; reading the first (source_id %r)",
            len(infos),
            name,
            infos[0].source_id(),
        )
    return infos[0]


def stream_format(info: Any) -> tuple[str, int, float, int]:
    """What a stream must keep to be read on after a reconnection: type, channels, rate, format."""
    return (info.type(), int(info.channel_count()), float(info.nominal_srate()), int(info.channel_format()))


class LSLInlet:
    """One opened inlet: the full info fetched once, the stream subscribed, the clock offset."""

    def __init__(
        self, pylsl: Any, info: Any, *, timeout: float, buffer_s: float, recover: bool, offset: float = 0.0
    ) -> None:
        self._pylsl = pylsl
        buflen = max(1, int(np.ceil(buffer_s)))
        self.inlet = pylsl.StreamInlet(info, max_buflen=buflen, recover=recover)
        # The full info must be cached before the first pull: liblsl's pull_chunk asks for it without
        # a timeout, which blocks for as long as the stream is lost.
        self.info = self.inlet.info(timeout)
        self.inlet.open_stream(timeout)
        self.offset = offset

    def estimate_offset(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for liblsl's first clock-offset estimate (about 0.6 s)."""
        try:
            self.offset = float(self.inlet.time_correction(timeout))
        except self._pylsl.util.TimeoutError:
            logger.warning(
                "no clock offset of %r within %g s; assuming %g", self.info.name(), timeout, self.offset
            )

    def refresh_offset(self) -> None:
        """Take liblsl's latest background estimate of the clock offset, if it has one."""
        try:
            self.offset = float(self.inlet.time_correction(0.0))
        except (self._pylsl.util.TimeoutError, self._pylsl.util.LostError):
            pass  # keep the previous estimate

    def close(self) -> None:
        """Unsubscribe from the stream; closing a dead inlet does not raise."""
        try:
            self.inlet.close_stream()
        except Exception:  # closing a dead inlet must not raise
            logger.debug("closing an LSL inlet failed", exc_info=True)
