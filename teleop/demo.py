"""``him demo``: the whole system in a few minutes, from nothing to a robot hand driven by EMG.

:func:`run_demo` runs these steps and writes their results into one folder (``./him-demo``):

1. **Data.** A small synthetic data set with the simulated demonstrator: the ``mini`` preset with
   :data:`TRAIN_SUBJECTS` (3) subjects × 10 motions × :data:`TRAIN_REPETITIONS` (3) repetitions, 1 s
   rest, the ``easy`` difficulty preset of :mod:`him.emg.subject` (smaller differences between people:
   with three training subjects of the default preset a recogniser does little better than chance on
   a fourth person's sEMG), into ``data/`` (kept, about 30 MB, so that the other verbs can be tried on
   it: ``him experiment him-demo/data``, ``him teleop --source file:him-demo/heldout.h5``).
2. **Held-out subject.** One more subject (id 3), never seen by the model, performing every motion
   once (``heldout.h5``): the recording replayed into the robot hand.
3. **Report.** The paper's protocols on the data set (:func:`him.evaluation.run_experiment`: within
   subject with as many folds as the repetitions allow, 3, and leave one subject out; every modality and
   classifier) and its report (:func:`him.evaluation.write_report`) in ``report/``.
4. **Model.** The ADAG recogniser on sEMG in window mode (0.2 s windows, 50 ms hop), fitted on every
   trial of the data set, in ``model.skops``.
5. **Teleoperation.** The held-out recording replayed as fast as possible through the online
   recogniser into the hand (``robot`` by default) (:class:`teleop.session.TeleopSession`, with the
   switch policy :data:`DEMO_SWITCH`), filmed into ``video.mp4`` (the demonstrator beside the hand,
   30 fps), its summary in ``summary.json``.

Recognising a person the model has never seen, from sEMG alone and from the first windows of each
motion, is the hard case: the report's leave-one-subject-out accuracy (trial mode, every window of a
trial) is about 68 % on sEMG and 86 % hybrid, and the online decisions on the held-out subject are
right for a third to a half of the motions (:data:`DEMO_SWITCH`). The video shows, in the header, the
executed motion in green when it matches the truth and in red when not.

Measured on the 2-core test machine (shared with other work): 99 s in all (data 19 s, held-out
subject 2 s, report 8 s, model 2 s, teleoperation and its video 69 s), 45 MB written (data 34 MB,
held-out recording 4 MB, model 4 MB, video 3 MB, report 0.8 MB): ``benchmarks/bench_teleop.py``.
``quick=True`` is a reduced run for the tests: 2 subjects × 3 motions × 2 repetitions and a held-out
subject of those 3 motions.

Everything is built in a staging folder beside the output and moved in only when every step has
succeeded, so an interrupted or failed demo leaves a previous one as it was. An existing output
folder is refused unless ``overwrite``; then only what a demo writes (:data:`DEMO_ENTRIES`) is
replaced, and a folder not written by a demo (no :data:`MARKER` in it) is refused even so.
"""

from __future__ import annotations

import os
import secrets
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from him.data import open_dataset, read_recording
from him.errors import InvalidInputError
from him.evaluation.experiment import run_experiment
from him.evaluation.experiment_config import ExperimentConfig
from him.evaluation.report import write_report
from him.recognition.features import trials_from_recording
from him.recognition.recognizer import Recognizer
from him.stream.replay import ReplaySource
from teleop.generate.dataset import generate_dataset, generate_subject
from teleop.generate.protocol import get_preset
from teleop.hands.description import resolve_hand
from teleop.session import TeleopSession
from teleop.video import VideoWriter

__all__ = [
    "DEMO_ENTRIES",
    "MARKER",
    "TRAIN_REPETITIONS",
    "TRAIN_SUBJECTS",
    "DemoResult",
    "check_demo_target",
    "replace_demo_entries",
    "run_demo",
]

TRAIN_SUBJECTS = 3
"""Subjects of the demo's data set (the model is fitted on all of them)."""
TRAIN_REPETITIONS = 3
"""Repetitions of every motion per subject (3 folds of within-subject cross-validation)."""
QUICK_MOTIONS = (0, 2, 8)
"""The motions of ``quick=True``: pinch, squeeze, rotary_step."""
QUICK_CLASSIFIERS = ("adag", "dag", "ovo", "ovr")
"""The classifiers of ``quick=True``'s report (k-NN with k = 5 needs more than its 3 training trials)."""
DEMO_SWITCH, DEMO_SETTLE_S = "settle", 0.3
"""The demo's switch policy (:mod:`teleop.session_decisions`): the hand executes the decision in effect
0.3 s after the recogniser's first one. Measured on three held-out subjects (ids 3–5, 30 motions) with
the demo's model on the robot hand: first decision (``"commit"``) right for 20 % of the motions,
transfer success 17 %, median delay 0.25–0.37 s; ``"settle"`` 0.3 s: 33 %, 30 %, 0.55 s; 0.5 s:
43 %, 23 %, 0.76 s (a later start leaves less of the motion before the person's offset stops it);
0.8 s: 33 %, 0 %."""
MARKER = ".him-demo"
"""File that marks a folder written by :func:`run_demo`."""
DEMO_ENTRIES = ("data", "heldout.h5", "report", "model.skops", "video.mp4", "summary.json", MARKER)
"""What :func:`run_demo` writes into its folder, and all that ``overwrite`` replaces."""


class DemoResult(NamedTuple):
    """What :func:`run_demo` wrote.

    Attributes:
        out: the output folder.
        steps: ``(step, seconds)`` of every step, in order.
        wall_s: total wall time, s.
        size_bytes: the folder's size after the demo (what it wrote).
        summary: the teleoperation summary (:meth:`teleop.metrics.SessionSummary.to_json`).
    """

    out: Path
    steps: tuple[tuple[str, float], ...]
    wall_s: float
    size_bytes: int
    summary: dict[str, Any]

    def describe(self) -> str:
        """A few lines saying where everything is and how the teleoperation went."""
        o = self.out
        m = self.summary["metrics"]["overall"]
        acc = m["decision_accuracy"]
        lines = [
            f"him demo finished in {self.wall_s:.0f} s; {self.size_bytes / 1e6:.1f} MB in {o}/:",
            f"  {o / 'video.mp4'}      the held-out subject's EMG driving the "
            f"{self.summary['settings']['hand']} hand (demonstrator left, hand right)",
            f"  {o / 'report' / 'report.md'}  the experiment report (accuracies, confusions, figures)",
            f"  {o / 'model.skops'}    the ADAG sEMG window-mode recogniser",
            f"  {o / 'summary.json'}   every online decision with its latencies, and the transfer metrics",
            f"  {o / 'data'}/          the data set; {o / 'heldout.h5'}  the held-out recording",
        ]
        if m["trials"]:
            delay = m["decision_delay_s"]["median"]
            lines.append(
                f"held-out subject: {m['trials']} motions, executed decision right for {100 * acc:.0f} % "
                + ("" if delay is None else f"(median delay {delay:.2f} s)")
                + (
                    ""
                    if m["transfer_success"] is None
                    else f", transfer success {100 * m['transfer_success']:.0f} %"
                )
            )
        return "\n".join(lines)


def check_demo_target(out: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Check, before any work, that the demo may write into ``out``.

    Returns:
        ``out`` as a Path.

    Raises:
        InvalidInputError: ``out`` is a file, lies under a file or in a folder that cannot be written;
            holds a previous demo and ``overwrite`` is False; or is a non-empty folder not written by a
            demo (no :data:`MARKER`).
    """
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise InvalidInputError(f"--out {p} is a file; expected a folder for the demo's outputs")
    if p.is_dir() and any(p.iterdir()):
        if not (p / MARKER).is_file():
            raise InvalidInputError(
                f"--out {p} exists and was not written by him demo (no {MARKER} in it); choose another "
                "folder, or empty it"
            )
        if not overwrite:
            raise InvalidInputError(
                f"--out {p} holds a previous demo; pass --overwrite to replace what it wrote "
                f"({', '.join(DEMO_ENTRIES[:-1])}), or choose another folder"
            )
    parent = (p if p.is_dir() else p.parent).resolve()
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InvalidInputError(f"--out {p} cannot be created: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InvalidInputError(f"--out {p} cannot be written: no write permission in {parent}")
    return p


def _size(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def replace_demo_entries(staging: Path, out: Path) -> None:
    """Replace the :data:`DEMO_ENTRIES` of ``out`` by those of ``staging``; leave everything else alone."""
    out.mkdir(parents=True, exist_ok=True)
    for name in DEMO_ENTRIES:
        old = out / name
        if old.is_dir() and not old.is_symlink():
            shutil.rmtree(old)
        elif old.exists() or old.is_symlink():
            old.unlink()
    for name in DEMO_ENTRIES:
        if (staging / name).exists():
            os.replace(staging / name, out / name)


def run_demo(
    out: str | os.PathLike[str] = "him-demo",
    *,
    overwrite: bool = False,
    hand: str = "robot",
    quick: bool = False,
    seed: int = 0,
    n_jobs: int = 2,
    progress: bool = True,
    log: Callable[[str], object] = lambda s: None,
) -> DemoResult:
    """Run the demo (see the module docstring) into ``out``.

    Args:
        out: the output folder.
        overwrite: replace a previous demo's outputs in ``out``.
        hand: the hand to drive: ``"robot"``, ``"human"`` or a hand ``.toml``.
        quick: the reduced run of the tests.
        seed: seed of the data set.
        n_jobs: worker processes of the data generation and the experiment.
        progress: progress bars.
        log: receives one line per step (``print`` in the command line).

    Raises:
        InvalidInputError: as :func:`check_demo_target`, or an unknown hand (both before any work).
        DataFormatError: a hand description that does not match its MJCF.
    """

    t_all = time.perf_counter()
    out = check_demo_target(out, overwrite=overwrite)
    description = resolve_hand(hand)
    protocol = get_preset("mini").replace(
        n_subjects=TRAIN_SUBJECTS, repetitions=TRAIN_REPETITIONS, difficulty="easy"
    )
    if quick:
        protocol = protocol.replace(n_subjects=2, repetitions=2, motions=QUICK_MOTIONS)
    staging = out.resolve().parent / f".{out.name}.partial-{secrets.token_hex(4)}"
    staging.mkdir(parents=True)
    steps: list[tuple[str, float]] = []

    def step(name: str, t0: float, detail: str) -> None:
        steps.append((name, time.perf_counter() - t0))
        log(f"[{len(steps)}/5] {name}: {detail} ({steps[-1][1]:.1f} s)")

    try:
        t0 = time.perf_counter()
        ds = generate_dataset(protocol, staging / "data", seed=seed, n_jobs=n_jobs, progress=progress)
        trials = sum(e.n_trials for e in ds.files)
        step("data", t0, f"{protocol.n_subjects} subjects, {trials} trials → {out / 'data'}")

        t0 = time.perf_counter()
        held_id = protocol.n_subjects
        entry = generate_subject(protocol.replace(repetitions=1), held_id, seed, staging)
        os.replace(staging / entry.file, staging / "heldout.h5")
        step("held-out subject", t0, f"subject {held_id}, {entry.n_trials} motions → {out / 'heldout.h5'}")

        t0 = time.perf_counter()
        kw: dict[str, Any] = {"classifiers": QUICK_CLASSIFIERS, "n_orders": 50} if quick else {}
        config = ExperimentConfig(n_splits=None, n_jobs=n_jobs, random_state=seed, **kw)
        result = run_experiment(staging / "data", config)
        write_report(result, staging / "report")
        best = max(result.config.modalities, key=lambda mo: result.accuracy("within", mo, "adag"))
        acc = {p: result.accuracy(p, best, "adag") for p in result.config.protocols}
        step(
            "report",
            t0,
            f"ADAG {best}: "
            + ", ".join(f"{p} {100 * a:.0f} %" for p, a in acc.items())
            + f" → {out / 'report' / 'report.md'}",
        )

        t0 = time.perf_counter()
        data = open_dataset(staging / "data")
        fit_trials, labels = [], []
        for rec in data.recordings(load_frames=False):
            ts = trials_from_recording(rec)
            fit_trials += ts.trials
            labels.append(ts.labels)
        model = Recognizer(modality="semg", classifier="adag", mode="window")
        model.fit(fit_trials, np.concatenate(labels))
        model.save(staging / "model.skops")
        step("model", t0, f"ADAG sEMG window mode on {len(fit_trials)} trials → {out / 'model.skops'}")

        t0 = time.perf_counter()
        held = read_recording(staging / "heldout.h5", load_frames=False)
        with (
            ReplaySource(held, realtime=False) as source,
            VideoWriter(staging / "video.mp4", fps=30) as video,
        ):
            session = TeleopSession(
                model,
                source,
                description,
                switch=DEMO_SWITCH,
                settle_s=DEMO_SETTLE_S,
                video=video,
                settings={"command": "him demo", "source_spec": "heldout.h5"},
            )
            summary = session.run(progress=progress)
        if summary.status == "interrupted":
            raise KeyboardInterrupt
        summary.write(staging / "summary.json")
        m = summary.metrics["overall"]
        step(
            "teleoperation",
            t0,
            f"{summary.stream['simulated_s']:.0f} s of EMG into the {description.name} "
            f"hand, {m['trials']} motions, executed decision right for "
            f"{100 * (m['decision_accuracy'] or 0):.0f} %"
            f" → {out / 'video.mp4'}",
        )
        (staging / MARKER).write_text("written by him demo; --overwrite replaces: " + ", ".join(DEMO_ENTRIES))
        replace_demo_entries(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    size = sum(_size(out / n) for n in DEMO_ENTRIES if (out / n).exists())
    return DemoResult(out, tuple(steps), time.perf_counter() - t_all, size, summary.to_json())
