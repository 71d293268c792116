"""``him evaluate-env`` and examples/05_evaluate_envs.py: the table, bad arguments, Ctrl-C."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import him.cli.app as app
import teleop  # noqa: F401  (MUJOCO_GL)
import teleop.cli_envs as cli_envs

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "05_evaluate_envs.py"
TELEOP = ["--env", "him/HIMTeleop-v0", "--quick", "--episodes", "1", "-q"]


@pytest.fixture
def him_main(monkeypatch):
    """``him`` with the evaluate-env verb registered (as the package's entry point will)."""
    real = app.entry_points

    def entry_points(group):
        eps = [e for e in real(group=group) if e.name != "evaluate-env"]
        verb = EntryPoint("evaluate-env", "teleop.cli_envs:register_evaluate_env", "him.commands")
        return [*eps, verb] if group == "him.commands" else eps

    monkeypatch.setattr(app, "entry_points", entry_points)
    return app.main


def test_the_verb_prints_and_writes_the_table(him_main, tmp_path, capsys):
    out = tmp_path / "table.md"
    assert him_main(["evaluate-env", *TELEOP, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    table = out.read_text()
    assert table in printed and f"wrote {out}" in printed
    rows = [line for line in table.splitlines() if line.startswith("| him/")]
    assert [r.split("|")[2].strip() for r in rows] == ["random", "expert", "recognizer"]
    returns = {r.split("|")[2].strip(): float(r.split("|")[4].split("±")[0]) for r in rows}
    assert returns["expert"] > returns["random"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--episodes", "0"], "argument --episodes: expected an integer ≥ 1, got '0'"),
        (["--seed", "-1"], "argument --seed: expected an integer seed in 0–2147483647, got '-1'"),
        (["--env", "him/Nope-v0"], "argument --env: invalid choice: 'him/Nope-v0'"),
    ],
)
def test_bad_arguments_are_refused_by_the_parser(him_main, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        him_main(["evaluate-env", *args])
    assert exc.value.code == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--model", "{tmp}/absent.skops"],
            "him evaluate-env: error: --model {tmp}/absent.skops: no such model file",
        ),
        (
            ["--out", "{tmp}/table.txt"],
            "him evaluate-env: error: --out {tmp}/table.txt: expected a file name ending in .md",
        ),
        (["--out", "{tmp}/no/table.md"], "folder {tmp}/no does not exist; create it first"),
        (["--hand", "octopus"], "him evaluate-env: error: unknown hand 'octopus'; expected one of: "),
    ],
)
def test_bad_files_and_hands_are_refused_before_any_episode(
    him_main, tmp_path, capsys, monkeypatch, args, message
):
    monkeypatch.setattr(cli_envs, "run_evaluation", lambda *a, **k: pytest.fail("ran episodes"))
    assert him_main(["evaluate-env", *[a.format(tmp=tmp_path) for a in args]]) == 2
    assert message.format(tmp=tmp_path) in capsys.readouterr().err


def test_an_existing_output_needs_overwrite(him_main, tmp_path, capsys, monkeypatch):
    out = tmp_path / "t.md"
    out.write_text("old")
    monkeypatch.setattr(cli_envs, "run_evaluation", lambda *a, **k: [])
    assert him_main(["evaluate-env", "--out", str(out)]) == 2
    assert "exists; pass --overwrite to replace it" in capsys.readouterr().err
    assert him_main(["evaluate-env", "--out", str(out), "--overwrite"]) == 0 and out.read_text() != "old"


def test_ctrl_c_exits_130_without_a_traceback_and_writes_nothing(him_main, tmp_path, capsys, monkeypatch):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_envs, "run_evaluation", interrupted)
    out = tmp_path / "t.md"
    assert him_main(["evaluate-env", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "him evaluate-env: interrupted; nothing was written" in err and "Traceback" not in err
    assert not out.exists()


def test_the_example_runs_quick_and_writes_its_table(tmp_path):
    out = tmp_path / "eval.md"
    cmd = [sys.executable, str(EXAMPLE), "--quick", "--env", "him/HIMTeleop-v0", "--out", str(out)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "| him/HIMTeleop-v0 | recognizer | 1 |" in out.read_text() and out.read_text() in run.stdout


def test_the_example_refuses_bad_arguments(tmp_path):
    run = subprocess.run(
        [sys.executable, str(EXAMPLE), "--episodes", "0"], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 2 and "--episodes must be at least 1, got 0" in run.stderr
    assert "Traceback" not in run.stderr
