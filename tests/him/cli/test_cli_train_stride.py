"""`him train --train-stride K|auto`: the windows a window-mode fit takes, said before it starts."""

from __future__ import annotations

import pytest


def _window_train(dataset, out, *extra: str) -> list[str]:
    """``him train DATASET`` of an sEMG window-mode model written to ``out``."""
    return ["train", str(dataset), "--modality", "semg", "--mode", "window", *extra, "--out", str(out)]


def test_an_explicit_stride_is_said_and_skips_the_costly_training_accuracy(two_reps, tmp_path, run_cli):
    out = tmp_path / "m.skops"
    code, printed, _ = run_cli(_window_train(two_reps, out, "--train-stride", "3"))
    assert code == 0 and out.is_file()
    assert "fitting on every 3rd window of each trial: " in printed and "windows (--train-stride)" in printed
    assert f"training accuracy not measured ('him evaluate {out} {two_reps}' classifies all " in printed


def test_auto_keeps_every_window_of_a_small_data_set(two_reps, tmp_path, run_cli):
    code, printed, _ = run_cli(_window_train(two_reps, tmp_path / "m.skops"))
    assert code == 0 and "fitting on every" not in printed and "training accuracy " in printed
    assert "not measured" not in printed


def test_auto_strides_a_large_one(two_reps, tmp_path, run_cli, monkeypatch):
    monkeypatch.setattr("him.recognition.window_stride.AUTO_MAX_WINDOWS", 40)
    code, printed, _ = run_cli(_window_train(two_reps, tmp_path / "m.skops"))
    assert code == 0
    line = next(ln for ln in printed.splitlines() if ln.startswith("fitting on every "))
    kept = int(line.split(": ")[1].split(" of ")[0].replace(",", ""))
    assert kept <= 40 and "(at most 40; --train-stride 1 fits on every window, for longer)" in line


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--mode", "window", "--train-stride", "0"],
            "argument --train-stride: expected 'auto' or an integer >= 1",
        ),
        (
            ["--mode", "window", "--train-stride", "two"],
            "argument --train-stride: expected 'auto' or an integer",
        ),
        (["--train-stride", "2"], "train_stride=2 subsamples the training windows; it needs mode='window'"),
    ],
)
def test_bad_strides_are_refused_before_any_work(two_reps, tmp_path, run_cli, extra, message):
    out = tmp_path / "m.skops"
    code, _, err = run_cli(["train", str(two_reps), "--modality", "semg", *extra, "--out", str(out)])
    assert code == 2 and message in err and not out.exists()
