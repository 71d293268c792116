"""A live EMG stream from the Lab Streaming Layer (LSL), with optional true labels from a marker stream.

:class:`LSLSource` resolves an EMG stream by name through ``pylsl`` (the ``lsl`` extra) and serves it
through the :class:`~him.stream.source.Source` contract; finding a stream and the opened inlets
(:class:`~him.stream.lsl_inlet.LSLInlet`) are in :mod:`him.stream.lsl_inlet`. How LSL's behaviour is
handled:

* **Format.** Any channel count and any regular rate, both taken from the stream's info; samples of
  any numeric channel format arrive as float32. Irregular-rate streams (``nominal_srate = 0``, such as
  marker streams) and string streams are refused. Channel names and units come from the stream's
  ``<desc><channels><channel><label>/<unit>`` entries (LSL's meta-data conventions).
* **Clock.** Timestamps are mapped to this machine's LSL clock by adding the inlet's
  ``time_correction()`` offset, estimated when the source opens (which takes about 0.6 s) and
  refreshed at every read from liblsl's background estimate. The offset is applied here rather than
  through the inlet's ``proc_clocksync`` post-processing because that raises a timeout inside a pull
  while the stream is lost, and delays the first pull.
* **Losses.** A gap between the last timestamp of one chunk and the first of the next larger than
  one sample period plus ``gap_tolerance_s`` is reported as :attr:`Chunk.gap_before` (the number of
  sample periods missing), and advances ``first_index`` by as much. This covers samples the inlet's
  buffer (``buffer_s``) dropped because the reader fell behind, and the time a stream was away.
* **Disappearance.** :meth:`read` returns None on timeouts; :attr:`connected` turns False when no
  sample arrived for ``lost_after_s`` seconds (or the stream was lost for good), and True again with
  the next sample. With ``recover=True`` (the default) liblsl reconnects by itself to a stream of the
  same name, type, channel count and ``source_id`` when one appears again (about 1–2 s after it
  does). A stream that cannot be recovered that way (``recover=False``, or a sender without a
  ``source_id``) raises LSL's lost error; the source then resolves the name again at most every
  ``reconnect_interval_s`` seconds during reads, and continues on the new stream.
* **Labels.** With ``marker_name``, a marker stream is read too; each marker (a motion name, id or
  ``"rest"``, see :func:`~him.stream.markers.parse_marker`) labels the EMG samples stamped from its
  time on (within half a sample period). Markers that arrive after the EMG samples they refer to
  label the following samples only, so a label change may show up to one chunk late. Unknown
  markers are logged and ignored.

pylsl is imported when a source is opened, never by importing this module.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from him._validation import check_positive
from him.errors import InvalidInputError
from him.stream._pylsl import channel_metadata, import_pylsl, units_from_lsl
from him.stream.lsl_inlet import LSLInlet, resolve_stream, stream_format
from him.stream.markers import MarkerTrack
from him.stream.source import Chunk, Source, check_timeout, check_units

__all__ = ["LOOPBACK_CONFIG", "LSLSource"]

LOOPBACK_CONFIG = """\
[ports]
IPv6 = disable
[multicast]
ResolveScope = machine
MachineAddresses = {127.0.0.1}
LinkAddresses = {}
SiteAddresses = {}
OrganizationAddresses = {}
GlobalAddresses = {}
[lab]
KnownPeers = {127.0.0.1}
"""
"""A liblsl configuration that keeps every stream and resolve on this machine's loopback interface.

Write it to a file and point the ``LSLAPICFG`` environment variable at it before pylsl is first used:
the tests and benchmarks do, so that nothing leaves 127.0.0.1.
"""

logger = logging.getLogger(__name__)


def _check_name(name: object, what: str) -> str:
    if not isinstance(name, str) or not name.strip():
        raise InvalidInputError(f"{what} must be a non-empty stream name, got {name!r}")
    return name


class LSLSource(Source):
    """A live EMG stream read from LSL; see the module docstring for how LSL is handled.

    Args:
        name: name of the EMG stream.
        marker_name: name of a marker stream whose markers give the true labels (None: no labels).
        timeout: seconds to wait for each step of opening a stream (resolve, info, subscribe, first
            clock offset).
        lost_after_s: :attr:`connected` is False after this long without a sample, s.
        units: units of the samples, one of :data:`~him.stream.source.UNITS`; None reads them from
            the stream's channel descriptions (``"microvolts"``, ``"uV"``, ``"-6"``, …; channels without
            one take the others'), and falls back to ``"counts"`` (no known scale) with a warning when
            none is known.
        class_names: names the markers use, indexed by label (default: the ten motions).
        recover: let liblsl reconnect lost streams that have a ``source_id`` (see the module docstring).
        buffer_s: seconds of samples the inlet keeps while the reader is busy; older ones are dropped
            (and reported as a gap).
        max_chunk_s: at most this many seconds of samples per chunk; the rest comes with the next read.
        gap_tolerance_s: timestamp jitter, s, above one sample period that is not yet a gap.
        reconnect_interval_s: least time between two attempts to resolve a lost stream again, s.

    Attributes:
        name, marker_name: the stream names.
        source_id: the EMG stream's ``source_id``.

    Raises:
        InvalidInputError: a bad argument, no stream of that name, an irregular-rate or string stream,
            channel descriptions with mixed units.
        DependencyNotInstalledError: pylsl is not installed (``pip install "him-skill-transfer[lsl]"``).
    """

    def __init__(
        self,
        name: str,
        *,
        marker_name: str | None = None,
        timeout: float = 5.0,
        lost_after_s: float = 1.0,
        units: str | None = None,
        class_names: Sequence[str] | None = None,
        recover: bool = True,
        buffer_s: float = 30.0,
        max_chunk_s: float = 0.5,
        gap_tolerance_s: float = 0.05,
        reconnect_interval_s: float = 1.0,
    ) -> None:
        self.name = _check_name(name, "name")
        self.marker_name = None if marker_name is None else _check_name(marker_name, "marker_name")
        timeout = check_positive(timeout, "timeout")
        self.lost_after_s = check_positive(lost_after_s, "lost_after_s")
        units = None if units is None else check_units(units)
        self._buffer_s = check_positive(buffer_s, "buffer_s")
        max_chunk_s = check_positive(max_chunk_s, "max_chunk_s")
        self.gap_tolerance_s = check_timeout(gap_tolerance_s, "gap_tolerance_s")
        self.reconnect_interval_s = check_timeout(reconnect_interval_s, "reconnect_interval_s")
        self._recover = bool(recover)
        self._track = None if self.marker_name is None else MarkerTrack(class_names)
        self._pylsl = pylsl = import_pylsl()

        info = resolve_stream(pylsl, self.name, timeout, "EMG")
        fs = float(info.nominal_srate())
        if fs <= 0:
            raise InvalidInputError(
                f"LSL stream {self.name!r} (type {info.type()!r}) has an irregular sampling rate; an EMG "
                "source needs a regular one (a marker stream goes in marker_name)"
            )
        if info.channel_format() == pylsl.cf_string:
            raise InvalidInputError(f"LSL stream {self.name!r} carries strings; an EMG source needs numbers")
        self._fs, self._n_channels = fs, int(info.channel_count())
        self.source_id = str(info.source_id())
        self._format = stream_format(info)
        self._emg: LSLInlet | None = self._open(info, timeout)
        labels, lsl_units = channel_metadata(self._emg.info)
        self._names = tuple(lab or f"ch{j}" for j, lab in enumerate(labels))
        try:
            self._units = units or self._units_from(lsl_units)
        except InvalidInputError:
            self._emg.close()
            raise
        dtypes = {
            pylsl.cf_float32: np.float32,
            pylsl.cf_double64: np.float64,
            pylsl.cf_int8: np.int8,
            pylsl.cf_int16: np.int16,
            pylsl.cf_int32: np.int32,
            pylsl.cf_int64: np.int64,
        }
        # liblsl writes each pull into this buffer in the stream's own format; chunks are float32 copies.
        n_max = max(1, round(max_chunk_s * fs))
        self._buf = np.empty((n_max, self._n_channels), dtypes[info.channel_format()])

        self._markers: LSLInlet | None = None
        if self._track is not None:
            self._track.tolerance_s = 0.5 / fs
            try:
                self._markers = self._open(
                    resolve_stream(pylsl, self.marker_name, timeout, "marker"), timeout
                )
            except BaseException:
                self._emg.close()
                raise
        # Both streams are subscribed before the clock is estimated, so that a publisher waiting for
        # consumers sees them together. The marker stream's offset then comes in the background;
        # until it does the EMG stream's stands in (the two usually come from one machine).
        self._emg.estimate_offset(timeout)
        if self._markers is not None:
            self._markers.offset = self._emg.offset
        self._next_index = 0
        self._last_t: float | None = None
        self._last_arrival = time.monotonic()
        self._next_reconnect = 0.0
        self._lost_offset = 0.0
        self._unknown_markers: set[str] = set()

    def _open(self, info: Any, timeout: float, offset: float = 0.0) -> LSLInlet:
        return LSLInlet(
            self._pylsl, info, timeout=timeout, buffer_s=self._buffer_s, recover=self._recover, offset=offset
        )

    def _units_from(self, lsl_units: list[str | None]) -> str:
        ours = {units_from_lsl(u) for u in lsl_units} - {None}
        if len(ours) > 1:
            raise InvalidInputError(
                f"LSL stream {self.name!r} mixes channel units {sorted(set(map(str, lsl_units)))}; "
                "pass units= if they are meant to be one"
            )
        found = ours.pop() if ours else None
        if found is None:
            logger.warning(
                "LSL stream %r declares channel units %s, none of ours; treating samples as 'counts' "
                "(pass units= to say otherwise)",
                self.name,
                sorted(set(map(str, lsl_units))),
            )
            return "counts"
        return found

    # -- the Source properties -------------------------------------------------------------------
    @property
    def fs(self) -> float:
        """The stream's nominal rate, Hz."""
        return self._fs

    @property
    def n_channels(self) -> int:
        """The stream's channel count."""
        return self._n_channels

    @property
    def units(self) -> str:
        """Units of the samples (see ``units`` of the constructor)."""
        return self._units

    @property
    def channel_names(self) -> tuple[str, ...]:
        """The channel labels of the stream's description (``ch{j}`` where absent)."""
        return self._names

    @property
    def connected(self) -> bool:
        """True while samples keep coming: the last one arrived less than ``lost_after_s`` ago."""
        if self._closed or self._emg is None:
            return False
        return time.monotonic() - self._last_arrival < self.lost_after_s

    # -- reading ---------------------------------------------------------------------------------
    def _read(self, timeout: float) -> Chunk | None:
        if self._emg is None and not self._reconnect(timeout):
            return None
        inlet = self._emg
        try:
            n, stamps = self._pull(inlet.inlet, timeout)
        except self._pylsl.util.LostError:
            logger.warning("LSL stream %r was lost; will resolve it again", self.name)
            self._emg = None
            self._lost_offset = inlet.offset
            inlet.close()
            return None
        self._poll_markers()
        if n == 0:
            return None
        self._last_arrival = time.monotonic()
        inlet.refresh_offset()
        timestamps = np.asarray(stamps, dtype=np.float64) + inlet.offset
        samples = self._buf[:n].astype(np.float32)
        gap = self._gap(float(timestamps[0]))
        labels = None
        if self._track is not None:
            labels = self._track.labels(timestamps)
            self._track.forget_before(float(timestamps[-1]))
        chunk = Chunk(samples, timestamps, labels, self._next_index + gap, gap)
        self._next_index = chunk.stop_index
        self._last_t = float(timestamps[-1])
        return chunk

    def _pull(self, inlet: Any, timeout: float) -> tuple[int, list[float]]:
        """Pull what is available now; if nothing is, wait up to ``timeout`` for one sample, then drain."""
        buf = self._buf
        _, stamps = inlet.pull_chunk(timeout=0.0, max_samples=len(buf), dest_obj=buf)
        if not stamps and timeout > 0:
            _, stamps = inlet.pull_chunk(timeout=timeout, max_samples=1, dest_obj=buf)
            if stamps and len(buf) > 1:
                _, more = inlet.pull_chunk(timeout=0.0, max_samples=len(buf) - 1, dest_obj=buf[1:])
                stamps = [*stamps, *more]
        return len(stamps), list(stamps)

    def _gap(self, t_first: float) -> int:
        """Sample periods missing between the previous chunk and a chunk starting at ``t_first``."""
        if self._last_t is None:
            return 0
        dt = t_first - self._last_t
        if dt > 1.0 / self._fs + self.gap_tolerance_s:
            return max(0, round(dt * self._fs) - 1)
        if dt < -self.gap_tolerance_s:
            logger.warning("LSL stream %r went back in time by %.3f s (a new sender clock?)", self.name, -dt)
        return 0

    def _poll_markers(self) -> None:
        if self._markers is None or self._track is None:
            return
        m = self._markers
        try:
            values, stamps = m.inlet.pull_chunk(timeout=0.0)
        except self._pylsl.util.LostError:
            logger.warning("LSL marker stream %r was lost; labels keep their last value", self.marker_name)
            self._markers = None
            return
        if not stamps:
            return
        m.refresh_offset()
        for value, t in zip(values, stamps, strict=True):
            v = value[0] if isinstance(value, list | tuple) else value
            try:
                self._track.add(v, float(t) + m.offset)
            except InvalidInputError as exc:
                if str(v) not in self._unknown_markers:
                    self._unknown_markers.add(str(v))
                    logger.warning("ignoring marker of stream %r: %s", self.marker_name, exc)

    def _reconnect(self, timeout: float) -> bool:
        """Resolve a lost stream again (rate-limited); True if it is open again."""
        now = time.monotonic()
        if now < self._next_reconnect:
            time.sleep(min(timeout, self._next_reconnect - now))
            return False
        self._next_reconnect = now + self.reconnect_interval_s
        pylsl = self._pylsl
        infos = pylsl.resolve_byprop("name", self.name, 1, max(timeout, 0.05))
        for info in infos:
            if stream_format(info) != self._format:
                logger.warning("LSL stream %r is back with another format; not reconnecting", self.name)
                continue
            try:
                # The first clock offset of the new inlet comes in the background (about 0.6 s);
                # until then the lost stream's offset stands in.
                self._emg = self._open(info, max(timeout, 0.05), offset=self._lost_offset)
            except (pylsl.util.TimeoutError, pylsl.util.LostError):
                return False
            logger.info("LSL stream %r reconnected (source_id %r)", self.name, info.source_id())
            return True
        return False

    def _close(self) -> None:
        for inlet in (self._emg, self._markers):
            if inlet is not None:
                inlet.close()
        self._emg = self._markers = None
