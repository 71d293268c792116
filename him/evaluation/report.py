"""The experiment report: Markdown with the paper's numbers beside ours (its text:
:mod:`him.evaluation.report_markdown`, whose names are re-exported here), PNG figures and results.json.

:func:`write_report` writes into a fresh staging directory next to the target and renames it into
place only when everything is written, so a failure or an interruption never leaves half a report
(and a replaced previous report is restored). The staging directory is made with the mode a plain
``mkdir`` gives (0o777 less the umask, usually 0o755), not ``tempfile.mkdtemp``'s private 0o700, so
the report has the usual permissions once renamed. The layout::

    OUT/report.md        tables (paper vs ours, every protocol) with the figures embedded
    OUT/results.json     him.evaluation.export.result_json: config, per-method rates, intervals, decisions
    OUT/figures/*.png    <protocol>_fig06_confusion_hybrid.png … (Figures 6–12 and node order)

The report states what every figure rests on: the protocol, the mode (trial, or window with its length,
hop and vote), the classes by name, and per accuracy its 95 % confidence interval and the number of
decisions (:mod:`him.evaluation.intervals`): Wilson's score interval where each trial is one decision,
the bootstrap over trials where a trial has several (windows; cross-session with every session pair),
whose Wilson interval over correlated windows would be too narrow (it is in results.json too).

An existing ``OUT`` is refused unless ``overwrite=True``; then it is replaced only when it holds a
previous report (a ``results.json`` and a ``report.md``), never an unrelated directory.
"""

from __future__ import annotations

import json
import logging
import os
import secrets
import shutil
from pathlib import Path

from tqdm.auto import tqdm

from him.errors import InvalidInputError
from him.evaluation.export import result_json
from him.evaluation.figures import (
    figure_confusion,
    figure_methods,
    figure_modalities,
    figure_order,
    figure_subjects,
)
from him.evaluation.report_markdown import (
    PAPER_ACCURACY,
    PAPER_PROCESSING_S,
    format_accuracy,
    paper_accuracy,
    render_markdown,
)
from him.evaluation.results import ExperimentResult
from him.recognition.model_file import check_writable_location

__all__ = [
    "PAPER_ACCURACY",
    "PAPER_PROCESSING_S",
    "check_report_target",
    "format_accuracy",
    "paper_accuracy",
    "render_markdown",
    "write_report",
]

logger = logging.getLogger(__name__)


def _figures(result: ExperimentResult, fig_dir: Path) -> dict[str, list[tuple[str, str]]]:
    """Draw every figure the run supports; per protocol a list of (caption, relative path)."""
    c = result.config
    main = "hybrid" if "hybrid" in c.modalities else c.modalities[0]
    ref = "adag" if "adag" in c.classifiers else c.classifiers[0]
    jobs = []
    for p in c.protocols:
        for num, m in (("06", "hybrid"), ("07", "semg"), ("08", "kinect")):
            if m in c.modalities:
                jobs.append(
                    (
                        p,
                        f"Fig. {int(num)}: confusion matrix, {m}, {ref.upper()}",
                        f"{p}_fig{num}_confusion_{m}.png",
                        figure_confusion,
                        (p, m, ref),
                    )
                )
        jobs.append(
            (
                p,
                f"Fig. 9: per-sensor comparison, {ref.upper()}",
                f"{p}_fig09_sensors.png",
                figure_modalities,
                (p, ref),
            )
        )
        jobs.append(
            (
                p,
                f"Fig. 10: per-subject rates, {main}, {ref.upper()}",
                f"{p}_fig10_subjects.png",
                figure_subjects,
                (p, main, ref),
            )
        )
        svm = [k for k in ("adag", "dag", "ovo", "ovr") if k in c.classifiers]
        if len(svm) > 1:
            jobs.append(
                (
                    p,
                    "Fig. 11: ADAG vs the other multi-class SVMs",
                    f"{p}_fig11_svm_methods.png",
                    figure_methods,
                    (p, main, svm, "Multi-class SVM methods"),
                )
            )
        other = [k for k in ("adag", "knn", "fcm", "fcm_seeded", "lda") if k in c.classifiers]
        if len(other) > 1:
            jobs.append(
                (
                    p,
                    "Fig. 12: ADAG vs the other machine-learning methods",
                    f"{p}_fig12_ml_methods.png",
                    figure_methods,
                    (p, main, other, "Machine-learning methods"),
                )
            )
        if p in result.order:
            jobs.append((p, "Node-order sensitivity, DAG vs ADAG", f"{p}_node_order.png", figure_order, (p,)))
    out: dict[str, list[tuple[str, str]]] = {p: [] for p in c.protocols}
    with tqdm(jobs, desc="figures", unit="fig", leave=False) as bar:  # closed on Ctrl-C too
        for p, caption, name, draw, args in bar:
            draw(result, *args, fig_dir / name)
            out[p].append((caption, f"figures/{name}"))
    return out


def check_report_target(out_dir: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
    """Check that a report can be written to ``out_dir`` (before an experiment is run).

    Returns:
        ``out_dir`` as a :class:`~pathlib.Path`.

    Raises:
        InvalidInputError: ``out_dir`` exists and ``overwrite`` is False, or it exists and is not a
            previous report; its parent directory does not exist, is (or is under) a file, or does not
            accept new files (:func:`him.recognition.model_file.check_writable_location`).
    """
    out = check_writable_location(out_dir)
    if out.exists():
        previous = out.is_dir() and (out / "results.json").is_file() and (out / "report.md").is_file()
        if not overwrite or not previous:
            what = (
                "holds a previous report; pass overwrite=True (--overwrite)"
                if previous
                else ("exists and is not a previous report; choose another directory")
            )
            raise InvalidInputError(f"output {out} {what}")
    return out


def _staging_dir(out: Path) -> Path:
    """A new empty directory ``.<name>.<8 hex>.tmp`` beside ``out``, mode 0o777 less the umask."""
    for _ in range(100):
        tmp = out.with_name(f".{out.name}.{secrets.token_hex(4)}.tmp")
        try:
            tmp.mkdir()  # mode 0o777 & ~umask, as any directory the user makes
        except FileExistsError:
            continue
        return tmp
    raise FileExistsError(f"cannot create a staging directory beside {out}: every name tried exists")


def write_report(
    result: ExperimentResult, out_dir: str | os.PathLike[str], *, overwrite: bool = False
) -> Path:
    """Write report.md, results.json and figures/ into ``out_dir`` (see the module docstring).

    Raises:
        InvalidInputError: as :func:`check_report_target`.
    """
    out = check_report_target(out_dir, overwrite=overwrite)
    tmp = _staging_dir(out)
    old = out.with_name(f".{out.name}.old")
    moved = False  # the previous report is at ``old``, and nothing at ``out`` yet
    try:
        (tmp / "figures").mkdir()
        figures = _figures(result, tmp / "figures")
        (tmp / "results.json").write_text(json.dumps(result_json(result), indent=1, default=str))
        (tmp / "report.md").write_text(render_markdown(result, figures), encoding="utf-8")
        if out.exists():
            shutil.rmtree(old, ignore_errors=True)
            os.replace(out, old)
            moved = True
            os.replace(tmp, out)
            moved = False
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        if moved and not out.exists():
            os.replace(old, out)
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    logger.info("report written to %s", out)
    return out
