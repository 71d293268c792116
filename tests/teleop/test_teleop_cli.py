"""``him teleop`` (and the refusals of ``him demo``): checks before running, a run, Ctrl-C in a subprocess.

The verbs are registered on a fresh parser here, as the ``him.commands`` entry points do once installed.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_teleop_session_data import data_dir, other_model, tiny_model, trial_model

import him.cli.app as app
from him.errors import InvalidInputError
from teleop.cli_teleop import parse_source, register_demo, register_teleop
from teleop.video import read_video_frames

SHIM = """
import argparse, sys
import him.cli.app as app
from teleop.cli_teleop import register_demo, register_teleop
_build = app.build_parser
def build():
    p = _build()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    if "teleop" not in sub.choices:
        register_teleop(sub)
        register_demo(sub)
    return p
app.build_parser = build
sys.exit(app.main(sys.argv[1:]))
"""


@pytest.fixture
def him(monkeypatch):
    """``him(*argv)`` → exit code, with the teleop verbs on the parser."""
    build = app.build_parser

    def with_verbs() -> argparse.ArgumentParser:
        p = build()
        sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        if "teleop" not in sub.choices:
            register_teleop(sub)
            register_demo(sub)
        return p

    monkeypatch.setattr(app, "build_parser", with_verbs)
    return lambda *argv: app.main([str(a) for a in argv])


@pytest.fixture(scope="module")
def files() -> dict[str, Path]:
    tiny_model()
    trial_model()
    other_model(1000.0, 16).save(data_dir() / "rate.skops")
    return {
        "rec": data_dir() / "tiny.h5",
        "model": data_dir() / "tiny.skops",
        "trial": data_dir() / "trial.skops",
        "rate": data_dir() / "rate.skops",
    }


def test_teleop_run_writes_the_summary(him, files, tmp_path, capsys):
    out = tmp_path / "s.json"
    rc = him(
        "teleop",
        "--model",
        files["model"],
        "--source",
        f"file:{files['rec']}",
        "--hand",
        "robot",
        "--duration",
        "6",
        "--no-realtime",
        "--summary",
        out,
        "-q",
    )
    assert rc == 0
    data = json.loads(out.read_text())
    assert data["status"] == "duration" and data["settings"]["hand"] == "robot"
    assert data["stream"]["simulated_s"] == pytest.approx(6.0)
    assert "overall" in data["metrics"] and data["decisions"]
    printed = capsys.readouterr().out
    assert "6.0 s of stream" in printed and f"wrote {out}" in printed


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--model", "{tmp}/none.skops"], r"--model .*none.skops: no such model file"),
        (["--model", "{trial}"], r"was fitted with mode='trial'; .* needs a model fitted with --mode window"),
        (["--model", "{rate}"], r"streams at 4000 Hz but the model was fitted at 1000 Hz"),
        (["--hand", "robto"], r"unknown hand 'robto'; expected one of: human, robot"),
        (["--hand", "{tmp}/nohand.toml"], r"nohand.toml: no such hand description file"),
        (["--source", "file:{tmp}/none.h5"], r"none.h5 does not exist"),
        (["--source", "camera:0"], r"unknown kind 'camera'; expected file:RECORDING"),
        (["--source", "file:{rec}#7"], r"is the recording of subject 0, not of subject 7"),
        (["--video", "{tmp}/missing/v.mp4"], r"--video .*v.mp4 cannot be written: folder .*missing does not"),
        (["--video", "{rec}/v.mp4"], r"--video .*v.mp4 cannot be written: .*tiny.h5 is a file, not a folder"),
        (["--video", "{tmp}/v.avi"], r"--video .*v.avi: expected a file name ending in .mp4"),
        (["--video", "{tmp}"], r"expected a file name ending in .mp4"),
        (["--summary", "{tmp}/missing/s.json"], r"--summary .*s.json cannot be written: folder"),
        (["--summary", "{existing}"], r"--summary .*exists; pass --overwrite to replace it"),
    ],
)
def test_teleop_refuses_bad_input_before_running(him, files, tmp_path, capsys, argv, match):
    (tmp_path / "existing.json").write_text("{}")
    fmt = {"tmp": tmp_path, "existing": tmp_path / "existing.json", **files}
    base = {"--model": str(files["model"]), "--source": f"file:{files['rec']}", "--hand": "robot"}
    args = [a.format(**fmt) for a in argv]
    for k in range(0, len(args), 2):
        base[args[k]] = args[k + 1]
    t0 = time.perf_counter()
    rc = him("teleop", *[x for kv in base.items() for x in kv], "--no-realtime", "--duration", "30", "-q")
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("him teleop: error: ") and __import__("re").search(match, err), err
    assert time.perf_counter() - t0 < 15  # refused before 30 s of stream were run
    assert not list(tmp_path.glob("*.mp4")) and not list(tmp_path.glob(".*.part.mp4"))


def test_viewer_without_a_display_is_refused(him, files, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    rc = him("teleop", "--model", files["model"], "--source", f"file:{files['rec']}", "--viewer")
    assert rc == 2
    assert "--viewer needs a display, and none is available" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("", r"--source is empty"),
        ("file:", r"names no recording"),
        ("file:rec.h5#x", r"the subject must be an integer id ≥ 0, got 'x'"),
        ("lsl:", r"names no stream"),
        ("synthetic:-1", r"the subject must be an integer id ≥ 0, got '-1'"),
        ("http://x", r"unknown kind 'http'"),
    ],
)
def test_parse_source_refuses_bad_forms(spec, match):
    with pytest.raises(InvalidInputError, match=match):
        parse_source(spec)


def test_parse_source_forms():
    assert parse_source("file:data/set#3") == ("file", "data/set", 3)
    assert parse_source("lsl:EMG one") == ("lsl", "EMG one", None)
    assert parse_source("synthetic") == ("synthetic", None, None)
    assert parse_source("synthetic:4") == ("synthetic", None, 4)


def test_demo_refuses_a_foreign_folder_and_a_previous_demo(him, tmp_path, capsys):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    assert him("demo", "--out", foreign, "--overwrite") == 2
    assert "exists and was not written by him demo" in capsys.readouterr().err
    previous = tmp_path / "him-demo"
    previous.mkdir()
    (previous / ".him-demo").write_text("")
    (previous / "video.mp4").write_text("")
    assert him("demo", "--out", previous) == 2
    assert "holds a previous demo; pass --overwrite" in capsys.readouterr().err
    a_file = tmp_path / "file"
    a_file.write_text("")
    assert him("demo", "--out", a_file) == 2
    assert "is a file; expected a folder" in capsys.readouterr().err


def _start(args: list[str], tmp_path: Path) -> subprocess.Popen:
    shim = tmp_path / "him_shim.py"
    shim.write_text(SHIM)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, str(shim), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp_path,
    )


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_finalises_the_video_and_writes_the_summary(files, tmp_path, sig, code):
    video, summary = tmp_path / "run.mp4", tmp_path / "run.json"
    proc = _start(
        [
            "teleop",
            "--model",
            str(files["model"]),
            "--source",
            f"file:{files['rec']}",
            "--video",
            str(video),
            "--summary",
            str(summary),
            "-q",
        ],
        tmp_path,
    )
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".run.*.part.mp4")) and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(2.5)  # real-time replay: about two seconds into the stream
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err and "Traceback" not in out
    assert ("terminated (SIGTERM)" if sig == signal.SIGTERM else "interrupted") in err
    frames = read_video_frames(video)
    assert len(frames) >= 5  # the video so far, finalised (about 2 s of it, fewer on a loaded machine)
    data = json.loads(summary.read_text())
    assert data["status"] == "interrupted" and data["video"]["frames"] == len(frames)
    assert not list(tmp_path.glob(".*.part.mp4"))
