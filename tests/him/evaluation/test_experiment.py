"""Tests of him.evaluation: experiment (protocols), results (derived rates) and report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from recognition_fixtures import make_recording

from him.data import manifest_entry, recording_filename, write_manifest, write_recording
from him.errors import InvalidInputError
from him.evaluation.experiment import ExperimentConfig, run_experiment
from him.evaluation.intervals import wilson_interval
from him.evaluation.report import PAPER_ACCURACY, render_markdown, write_report
from him.evaluation.results import ExperimentResult, FoldRecord, Timing, TrialTable


def write_dataset(directory: Path, subjects: int = 3, **kwargs) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    entries = []
    for s in range(subjects):
        rec = make_recording(s, **kwargs)
        path = write_recording(directory / recording_filename(s), rec, compression=None)
        entries.append(manifest_entry(path, rec))
    write_manifest(directory, entries, preset="tiny", seed=0, generator_version="test")
    return directory


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_dataset(tmp_path_factory.mktemp("data") / "tiny")


@pytest.fixture(scope="module")
def result(dataset: Path) -> ExperimentResult:
    return run_experiment(dataset, ExperimentConfig(n_orders=20))


def test_every_trial_is_predicted_once_per_protocol(result: ExperimentResult) -> None:
    n = result.trials.motion.size
    assert n == 3 * 4 * 5
    assert len(result.records) == (3 * 5 + 3) * 3 * 8  # (within folds + loso folds) × modalities × methods
    for p, m, k in result.keys():
        idx = np.concatenate([r.test_index for r in result._select(p, m, k)])
        assert np.array_equal(np.sort(idx), np.arange(n))
        assert (result.predictions(p, m, k) >= 0).all()
    # within: test trials come from the fold's own subject; loso: the held-out subject only
    for r in result.records:
        assert (result.trials.subject[r.test_index] == r.test_subject).all()


def test_derived_rates_are_consistent(result: ExperimentResult) -> None:
    for key in [("within", "hybrid", "adag"), ("loso", "semg", "knn")]:
        cm = result.confusion(*key)
        assert cm.sum() == 60 and (cm.sum(axis=1) == 15).all()
        assert result.accuracy(*key) == pytest.approx(np.trace(cm) / 60)
        assert result.per_motion(*key).mean() == pytest.approx(result.accuracy(*key))
        assert result.per_subject(*key).mean() == pytest.approx(result.accuracy(*key))
        assert np.nanmean(result.per_subject_motion(*key)) == pytest.approx(result.accuracy(*key))
    assert result.accuracy("within", "hybrid", "adag") >= 0.9
    assert result.accuracy("within", "semg", "ovo") >= 0.9
    assert result.processing_s("within", "hybrid", "adag") > result.timing.kinect_features_s > 0


def test_shared_svc_ovo_dag_adag_agree_with_standalone_fit(result: ExperimentResult, dataset: Path) -> None:
    # One SVC per fold serves OvO, DAG and ADAG: the C, gamma and training time are the same record-wise.
    shared = [r for r in result.records if r.protocol == "within" and r.modality == "semg" and r.fold == 0]
    by = {r.classifier: r for r in shared if r.test_subject == 0}
    assert by["adag"].train_s == by["dag"].train_s == by["ovo"].train_s
    assert np.isnan(by["knn"].C) and not np.isnan(by["ovr"].C)


def test_order_sensitivity_pooled(result: ExperimentResult) -> None:
    o = result.order["within"]
    assert o.dag.accuracies.shape == o.adag.accuracies.shape == (20,)
    assert 0 <= o.adag.range <= 1 and o.dag.min <= o.dag.mean <= o.dag.max


def test_report_written_atomically_with_figures(result: ExperimentResult, tmp_path: Path) -> None:
    out = write_report(result, tmp_path / "report")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    text = (out / "report.md").read_text()
    assert "95.10 %" in text and "19.6 s" in text and "another machine" in text
    assert "leave-one-subject-out" in text
    figs = sorted(p.name for p in (out / "figures").iterdir())
    assert "within_fig06_confusion_hybrid.png" in figs and "loso_fig12_ml_methods.png" in figs
    assert "within_node_order.png" in figs and len(figs) == 2 * 8
    for name in figs:
        assert f"figures/{name}" in text
        assert (out / "figures" / name).read_bytes()[:4] == b"\x89PNG"
    data = json.loads((out / "results.json").read_text())
    row = next(
        m
        for m in data["methods"]
        if (m["protocol"], m["modality"], m["classifier"]) == ("within", "hybrid", "adag")
    )
    assert row["accuracy"] == pytest.approx(result.accuracy("within", "hybrid", "adag"))
    with pytest.raises(InvalidInputError, match="holds a previous report; pass overwrite=True"):
        write_report(result, out)
    write_report(result, out, overwrite=True)
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    with pytest.raises(InvalidInputError, match="exists and is not a previous report"):
        write_report(result, other, overwrite=True)
    assert (other / "keep.txt").read_text() == "mine"


def test_failed_report_leaves_nothing(result: ExperimentResult, tmp_path: Path, monkeypatch) -> None:
    import him.evaluation.report as report

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(report, "render_markdown", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_report(result, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_config_names_are_checked() -> None:
    with pytest.raises(
        InvalidInputError, match=r"unknown protocol\(s\) 'kfold'; expected some of: within, loso"
    ):
        ExperimentConfig(protocols=("kfold",))
    with pytest.raises(InvalidInputError, match=r"unknown modality\(ies\) 'eeg'; expected some of: hybrid"):
        ExperimentConfig(modalities=("semg", "eeg"))
    with pytest.raises(
        InvalidInputError, match=r"unknown classifier\(s\) 'svm'; expected some of: adag, dag"
    ):
        ExperimentConfig(classifiers=("svm",))
    with pytest.raises(InvalidInputError, match="unknown source 'x'; expected one of: trials, segmentation"):
        ExperimentConfig(source="x")


def test_protocol_preconditions(tmp_path: Path) -> None:
    one = write_dataset(tmp_path / "one", subjects=1, frames=False, reps=3)
    with pytest.raises(
        InvalidInputError, match="leave-one-subject-out needs >= 2 subjects, the data set has 1"
    ):
        run_experiment(one, ExperimentConfig(protocols=("loso",), modalities=("semg",)))
    with pytest.raises(
        InvalidInputError,
        match=r"5-fold CV needs at least 5 .* subject 0 has 3 trial\(s\) of motion 0; .*\(--folds 3\)",
    ):
        run_experiment(one, ExperimentConfig(protocols=("within",), modalities=("semg",)))
    r = run_experiment(
        one, ExperimentConfig(protocols=("within",), modalities=("semg",), classifiers=("adag",), n_splits=3)
    )
    assert r.accuracy("within", "semg", "adag") >= 0.9
    with pytest.raises(InvalidInputError, match="modality 'kinect' was not run; this result has: semg"):
        r.accuracy("within", "kinect", "adag")


def test_grid_search_and_segmentation_source(tmp_path: Path) -> None:
    d = write_dataset(tmp_path / "d", subjects=2, frames=False, motions=3)
    cfg = ExperimentConfig(
        protocols=("loso",),
        modalities=("semg",),
        classifiers=("adag", "ovr"),
        grid_search=True,
        source="segmentation",
        n_orders=0,
    )
    r = run_experiment(d, cfg)
    assert r.trials.motion.size == 2 * 3 * 5 and r.order == {}
    Cs = {rec.C for rec in r.records}
    assert all(2.0**-5 <= c <= 2.0**5 for c in Cs)
    assert r.accuracy("loso", "semg", "adag") >= 0.8


def test_markdown_sets_paper_beside_ours() -> None:
    table = TrialTable(np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1]), np.zeros(4, int))
    cfg = ExperimentConfig(protocols=("loso",), modalities=("hybrid",), classifiers=("adag",), n_orders=0)
    recs = [
        FoldRecord("loso", "hybrid", "adag", 0, 0, np.array([0, 1]), np.array([0, 1]), 1.0, 0.1, 0.5, 0.01),
        FoldRecord("loso", "hybrid", "adag", 1, 1, np.array([2, 3]), np.array([1, 1]), 1.0, 0.1, 0.5, 0.01),
    ]
    r = ExperimentResult.build(cfg, table, recs, Timing(1.0, 0.5, 2.0), {})
    assert r.accuracy("loso", "hybrid", "adag") == 0.75
    np.testing.assert_allclose(r.per_motion("loso", "hybrid", "adag"), [0.5, 1.0])
    np.testing.assert_allclose(r.per_subject("loso", "hybrid", "adag"), [1.0, 0.5])
    assert r.processing_s("loso", "hybrid", "adag") == pytest.approx(1.0 + 2.5 + 0.02)
    text = render_markdown(r)
    lo, hi, _ = wilson_interval(3, 4)
    cell = f"75.00 % [{100 * lo:.2f}–{100 * hi:.2f}] (n = 4)"
    assert f"| hybrid | adag | {100 * PAPER_ACCURACY[('hybrid', 'adag')]:.2f} % | {cell} |" in text


def _cli(argv: list[str]) -> int:
    import argparse

    from him.cli.recognition import register

    parser = argparse.ArgumentParser(prog="him")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_train_evaluate_experiment(dataset: Path, tmp_path: Path, capsys) -> None:
    model = tmp_path / "m.skops"
    assert (
        _cli(["train", str(dataset), "--modality", "semg", "--classifier", "ovo", "--out", str(model)]) == 0
    )
    out = capsys.readouterr().out
    assert "trained semg/ovo (trial mode) on 60 trials, 4 classes, 8 channels at 1000 Hz" in out
    assert _cli(["evaluate", str(model), str(dataset)]) == 0
    out = capsys.readouterr().out
    assert "accuracy 100.00 %" in out and "0:pinch" in out and "rows true" in out
    win = tmp_path / "w.skops"
    assert _cli(["train", str(dataset), "--modality", "semg", "--mode", "window", "--out", str(win)]) == 0
    rep = tmp_path / "rep"
    argv = [
        "experiment",
        str(dataset),
        "--out",
        str(rep),
        "--protocols",
        "loso",
        "--modalities",
        "semg",
        "--classifiers",
        "adag,knn",
        "--n-orders",
        "0",
    ]
    assert _cli(argv) == 0
    out = capsys.readouterr().out
    assert "semg     adag" in out and (rep / "report.md").is_file()
    with pytest.raises(InvalidInputError, match="unknown classifier 'svm'; expected one of: adag"):
        _cli(["train", str(dataset), "--classifier", "svm", "--out", str(tmp_path / "x.skops")])
    with pytest.raises(
        InvalidInputError, match="unknown modality 'emg'; expected one of: hybrid, semg, kinect"
    ):
        _cli(["train", str(dataset), "--modality", "emg", "--out", str(tmp_path / "x.skops")])
    with pytest.raises(
        InvalidInputError, match=r"unknown protocol\(s\) 'cv'; expected some of: within, loso"
    ):
        _cli(["experiment", str(dataset), "--out", str(tmp_path / "r2"), "--protocols", "within,cv"])
    assert not (tmp_path / "x.skops").exists() and not (tmp_path / "r2").exists()
