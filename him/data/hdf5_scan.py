"""What a recording file may contain, and a probe that touches its metadata; both need only h5py.

* :func:`structure_problems` lists what would make a reader leave the file: soft, external and
  user-defined links at the root, datasets whose raw data live in other files (HDF5 external storage)
  or in other datasets (virtual datasets), and filters other than those the writer uses (an unknown
  filter makes HDF5 look for a plugin library to load). It inspects link records and dataset creation
  property lists only: it follows no link and reads no data.
* :func:`touch_metadata` performs every metadata read a reader of the format performs — link records,
  object headers, dtypes and shapes of the root datasets, every attribute of the root and of each
  dataset, and the content of datasets holding strings or variable-length data (stored in the file's
  global heap) — catching every error, so that it ends wherever the reader would end.

Some corruptions make the HDF5 library itself loop forever or crash while it decodes attributes (for
instance an object of a global heap collection whose header is zeroed has length 0, and the
collection's parser never advances). No exception handler can stop that, so
:mod:`him.data.hdf5_probe` runs :func:`touch_metadata` in a child process (``python hdf5_scan.py
FILE``) with a timeout before a reader touches a file it did not write. This module imports only the
standard library, numpy and h5py, so that the child starts in a fraction of a second.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator

import h5py
from h5py import h5d, h5i, h5l, h5o, h5t, h5z

__all__ = [
    "ALLOWED_FILTERS",
    "MAX_TOUCHED_ELEMENTS",
    "hard_datasets",
    "main",
    "structure_problems",
    "touch_metadata",
]

ALLOWED_FILTERS: dict[int, str] = {
    h5z.FILTER_DEFLATE: "gzip",
    h5z.FILTER_SHUFFLE: "shuffle",
    h5z.FILTER_FLETCHER32: "fletcher32",
    32000: "lzf",
}
"""HDF5 filter ids a recording may use (the writer's gzip, shuffle and lzf, plus checksums)."""

MAX_TOUCHED_ELEMENTS = 65536
"""Datasets of strings or variable-length data up to this many elements are read by the probe."""

_LINK_KINDS = {h5l.TYPE_SOFT: "a soft link", h5l.TYPE_EXTERNAL: "an external link"}


def _names(group: h5py.Group) -> list[bytes]:
    """Link names of ``group`` as stored (bytes), without following any link."""
    return [n.encode("utf-8", "surrogateescape") if isinstance(n, str) else n for n in group]


def _text(name: bytes) -> str:
    return name.decode("utf-8", "replace")


def hard_datasets(f: h5py.File) -> Iterator[tuple[str, h5d.DatasetID]]:
    """The root's hard links to datasets, as ``(name, DatasetID)``; other links are skipped."""
    for name in _names(f):
        if f.id.links.get_info(name).type != h5l.TYPE_HARD:
            continue
        oid = h5o.open(f.id, name)
        if h5i.get_type(oid) == h5i.DATASET:
            yield _text(name), oid


def structure_problems(f: h5py.File) -> list[str]:
    """What, at the root of ``f``, would make a reader read outside the file (empty if nothing).

    Each problem is a sentence naming the object, e.g. ``"'emg' is an external link to
    'other.h5:/emg'"``. Groups are allowed (a reader does not enter them) and only the root's links
    are checked, since a reader opens nothing else.
    """
    problems = []
    for name in _names(f):
        kind = f.id.links.get_info(name).type
        if kind in _LINK_KINDS:
            target = f.id.links.get_val(name)
            if isinstance(target, tuple):
                target = ":".join(_text(t) for t in target)
            elif isinstance(target, bytes):
                target = _text(target)
            problems.append(f"'{_text(name)}' is {_LINK_KINDS[kind]} to {target!r}")
        elif kind != h5l.TYPE_HARD:
            problems.append(f"'{_text(name)}' is a user-defined link (type {kind})")
    for name, ds in hard_datasets(f):
        problems.extend(_dataset_problems(name, ds))
    return problems


def _dataset_problems(name: str, ds: h5d.DatasetID) -> list[str]:
    plist = ds.get_create_plist()
    if plist.get_layout() == h5d.VIRTUAL:
        return [f"dataset '{name}' is a virtual dataset (its data are taken from other datasets or files)"]
    out = []
    n_external = plist.get_external_count()
    if n_external:
        files = sorted({_text(plist.get_external(i)[0]) for i in range(n_external)})
        out.append(f"dataset '{name}' keeps its raw data in external file(s) {files} (HDF5 external storage)")
    for i in range(plist.get_nfilters()):
        code, _, _, fname = plist.get_filter(i)
        if code not in ALLOWED_FILTERS:
            out.append(
                f"dataset '{name}' uses HDF5 filter {code} ({_text(fname)!r}); a recording uses only "
                f"{', '.join(ALLOWED_FILTERS.values())}"
            )
    return out


def _attempt(fn: Callable[[], object]) -> None:
    try:
        fn()
    except Exception:  # the probe only has to end; the reader reports the error
        pass


def _touch_attrs(obj: h5py.HLObject) -> None:
    for key in list(obj.attrs):
        _attempt(lambda key=key: obj.attrs[key])


def _touch_dataset(ds: h5py.Dataset) -> None:
    _attempt(lambda: (ds.dtype, ds.shape))
    _touch_attrs(ds)
    tid = ds.id.get_type()
    heap = tid.detect_class(h5t.VLEN) or tid.detect_class(h5t.STRING)
    if heap and ds.id.get_space().get_simple_extent_npoints() <= MAX_TOUCHED_ELEMENTS:
        _attempt(lambda: ds[()])


def touch_metadata(f: h5py.File) -> None:
    """Perform, in a reader's order, every metadata read of the format on ``f``; never raises.

    Touches the link records and the structure of the root (:func:`structure_problems`), every root
    attribute, and for each root dataset (hard links only; no link is followed) its dtype, shape and
    attributes, and the content of those holding strings or variable-length data (at most
    :data:`MAX_TOUCHED_ELEMENTS` elements; a reader refuses larger ones).
    """
    _attempt(lambda: structure_problems(f))
    _touch_attrs(f)
    try:
        names = [name for name, _ in hard_datasets(f)]
    except Exception:  # an unreadable root: nothing more to touch
        return
    for name in names:
        _attempt(lambda name=name: _touch_dataset(f[name]))


def main(argv: list[str]) -> int:
    """``python hdf5_scan.py FILE...``: open each FILE read-only and :func:`touch_metadata`, printing a
    line ``done`` (flushed) after each; exit status 0."""
    if len(argv) < 2:
        print("usage: hdf5_scan.py FILE...", file=sys.stderr)
        return 2
    for name in argv[1:]:
        try:
            with h5py.File(name, "r") as f:
                touch_metadata(f)
        except Exception:  # a file HDF5 cannot open is refused fast in-process too
            pass
        print("done", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
