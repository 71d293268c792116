"""Label tracks and trials of imported recordings.

Every importer ends with a per-sample label track: a motion id ≥ 0, or ``REST_LABEL`` (-1) at rest.
Motion ids index ``attrs["class_names"]``. Three sources of labels are turned into that track here:

* named events (XDF markers, EDF+ annotations): :func:`resolve_classes` gives each name a motion id,
  and :func:`events_to_labels` holds each event's id from its onset to its end (its duration when
  it has one, else the next event);
* integer labels (NinaPro ``restimulus``, NPZ ``label``): :func:`integer_labels`, where one value
  (0 in NinaPro and the Myo files) is rest and every other value is its own motion id;
* one label per file (a folder of CSV trials), built by the CSV importer itself.

A name is rest when it is one of :data:`REST_NAMES` (case and spaces ignored). :func:`build_trials`
then cuts the trials: contiguous runs of one non-rest label, also broken where a ``split`` track
changes (the file a sample came from); repetition is the run's index among that motion's runs, or
the value of a ``repetition`` track where the format has one.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from him._validation import format_choices
from him.data.recording import make_trials
from him.errors import DataFormatError
from him.motions import REST_LABEL

__all__ = ["REST_NAMES", "build_trials", "events_to_labels", "integer_labels", "is_rest", "resolve_classes"]

log = logging.getLogger(__name__)

REST_NAMES: frozenset[str] = frozenset({"rest", "relax", "no motion", "no_motion", "nomotion"})
"""Event and class names that mean rest (compared in lower case, surrounding spaces stripped)."""

_SHOWN = 12  # names listed in an error message


def is_rest(name: str) -> bool:
    """True if ``name`` (an event or class name) means rest."""
    return name.strip().lower() in REST_NAMES


def _listing(names: Sequence[str]) -> str:
    more = f", … ({len(names)} in all)" if len(names) > _SHOWN else ""
    return format_choices(repr(n) for n in names[:_SHOWN]) + more


def resolve_classes(
    observed: Sequence[str], classes: Sequence[str] | None, where: str
) -> tuple[list[str], dict[str, int]]:
    """Class names and the motion id of each event name.

    Args:
        observed: the distinct event names, in order of first appearance.
        classes: the class names the user gave (``--classes``), indexed by motion id; entries that
            mean rest keep their place but are no motion. None: every observed name that is not rest
            is a class, numbered in order of first appearance.
        where: the file, for messages.

    Returns:
        ``(class_names, ids)``: ``ids`` maps each observed name that names a class (compared without
        case and surrounding spaces) to its motion id; other names (rest, or not a class) are absent.

    Raises:
        DataFormatError: ``classes`` given and no observed name (other than rest) is one of them.
    """
    names = [str(n) for n in observed]
    if classes is None:
        class_names = [n.strip() for n in names if not is_rest(n)]
        class_names = list(dict.fromkeys(class_names))
    else:
        class_names = [str(c).strip() for c in classes]
    index = {c.lower(): i for i, c in enumerate(class_names) if not is_rest(c)}
    ids = {n: index[n.strip().lower()] for n in names if n.strip().lower() in index}
    events = [n for n in names if not is_rest(n)]
    if classes is not None and events and not ids:
        raise DataFormatError(
            f"{where}: no event names one of the classes; events: {_listing(events)}; classes: "
            f"{_listing(class_names)} (--classes lists the class names, in motion-id order)"
        )
    ignored = [n for n in events if n not in ids]
    if ignored:
        log.info("%s: events that name no class end the previous one: %s", where, _listing(ignored))
    return class_names, ids


def events_to_labels(
    n: int, onsets: np.ndarray, ids: np.ndarray, stops: np.ndarray | None = None
) -> np.ndarray:
    """Per-sample labels from events.

    Args:
        n: number of samples.
        onsets: (k,) int sample index of each event (clipped to [0, n]).
        ids: (k,) int motion id of each event, -1 for an event that is rest or names no class.
        stops: (k,) int end sample (exclusive) of each event, or -1 where the event has no duration;
            None: no event has one. An event without a duration lasts until the next event (or the
            end of the recording).

    Returns:
        (n,) int16 labels, ``REST_LABEL`` outside every event.
    """
    onsets = np.clip(np.asarray(onsets, np.int64), 0, n)
    ids = np.asarray(ids, np.int64)
    order = np.argsort(onsets, kind="stable")
    onsets, ids = onsets[order], ids[order]
    ends = np.append(onsets[1:], n)
    if stops is not None:
        s = np.asarray(stops, np.int64)[order]
        ends = np.where(s >= 0, np.clip(s, onsets, n), ends)
    active = np.searchsorted(onsets, np.arange(n), side="right") - 1
    labels = np.full(n, REST_LABEL, np.int16)
    inside = active >= 0
    a = active[inside]
    hit = np.arange(n)[inside] < ends[a]
    labels[np.flatnonzero(inside)[hit]] = ids[a[hit]]
    return labels


def integer_labels(
    raw: np.ndarray, *, rest_value: int, classes: Sequence[str] | None, prefix: str, where: str
) -> tuple[np.ndarray, list[str]]:
    """Motion ids and class names from integer labels in which ``rest_value`` (and any value < 0) is rest.

    Args:
        raw: (n,) labels, integers (any numeric dtype holding integral values).
        rest_value: the value that means rest.
        classes: class names indexed by motion id, or None for ``f"{prefix}_{id}"`` (and "rest" at
            ``rest_value`` when it is ≥ 0).
        prefix: stem of the default class names.
        where: the file and key, for messages.

    Returns:
        ``(labels, class_names)``: (n,) int16 motion ids, ``REST_LABEL`` at rest.

    Raises:
        DataFormatError: non-integral values, ids beyond int16, or ``classes`` too short for the
            largest id.
    """
    v = np.asarray(raw).reshape(-1)
    if v.dtype.kind == "f":
        if not np.all(np.isfinite(v)) or np.any(v != np.rint(v)):
            raise DataFormatError(f"{where}: labels must be integers, got non-integral values")
    elif v.dtype.kind not in "iub":
        raise DataFormatError(f"{where}: labels must be integers, got dtype {v.dtype}")
    v = v.astype(np.int64)
    rest = (v == rest_value) | (v < 0)
    top = int(v[~rest].max()) if np.any(~rest) else -1
    if top > np.iinfo(np.int16).max:
        raise DataFormatError(f"{where}: label {top} is beyond the int16 motion ids of the format")
    labels = np.where(rest, REST_LABEL, v).astype(np.int16)
    if classes is not None:
        names = [str(c).strip() for c in classes]
        if len(names) <= top:
            raise DataFormatError(
                f"{where}: labels go up to {top} but {len(names)} class names were given "
                f"({_listing(names)}); --classes names ids 0–{top} (rest included)"
            )
    else:
        names = [f"{prefix}_{i}" for i in range(top + 1)]
        if 0 <= rest_value <= top:
            names[rest_value] = "rest"
    return labels, names


def build_trials(
    labels: np.ndarray,
    *,
    split: np.ndarray | None = None,
    repetition: np.ndarray | None = None,
    where: str = "",
) -> tuple[np.ndarray, np.ndarray, str]:
    """Trials of a label track: contiguous runs of one non-rest label.

    Args:
        labels: (n,) int16 motion ids, ``REST_LABEL`` at rest.
        split: (n,) int track whose changes also end a run (the source file of each sample), or None.
        repetition: (n,) int repetition number of each sample (the format's own), or None. A run's
            repetition is the value at its start minus the smallest value over all trials (so
            numbering from 1 or from 0 both give 0-based repetitions).
        where: the file, for messages.

    Returns:
        ``(trials, emg_trial, repetition_source)``: the trial table, (n,) int16 trial index per
        sample (-1 outside trials), and how repetitions were numbered ("run" or "field"). When the
        repetition track gives two runs of one motion the same number, repetitions are numbered by
        run instead (logged).
    """
    n = labels.shape[0]
    breaks = np.diff(labels) != 0
    if split is not None:
        breaks |= np.diff(split) != 0
    change = np.flatnonzero(breaks) + 1
    starts = np.concatenate([[0], change]).astype(np.int64)
    stops = np.concatenate([change, [n]]).astype(np.int64)
    keep = labels[starts] != REST_LABEL
    starts, stops = starts[keep], stops[keep]
    motion = labels[starts].astype(np.int64)
    by_run = np.zeros(len(motion), np.int64)
    for m in np.unique(motion):
        sel = motion == m
        by_run[sel] = np.arange(int(sel.sum()))
    reps, source = by_run, "run"
    if repetition is not None and len(motion):
        field = np.asarray(repetition, np.int64)[starts]
        field = field - field.min()
        pairs = set(zip(motion.tolist(), field.tolist(), strict=True))
        if len(pairs) == len(motion):
            reps, source = field, "field"
        else:
            log.warning(
                "%s: the repetition field gives %d runs of one motion the same number; repetitions are "
                "numbered by run instead",
                where,
                len(motion) - len(pairs),
            )
    if len(starts) > np.iinfo(np.int16).max:
        raise DataFormatError(f"{where}: {len(starts)} trials; the format holds at most 32767 per recording")
    emg_trial = np.full(n, -1, np.int16)
    sample = np.arange(n)
    k = np.searchsorted(starts, sample, side="right") - 1
    inside = k >= 0
    inside[inside] = sample[inside] < stops[k[inside]]
    emg_trial[inside] = k[inside]
    return make_trials(starts, stops, motion, reps), emg_trial, source
