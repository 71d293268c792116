"""Output piped into a reader that has gone (`him motions | head -1`) ends the verb quietly with 141;
any other broken pipe is an error line like any other."""

import errno
import os
import subprocess
import sys

import pytest

from him.cli.argtypes import BROKEN_PIPE

pytestmark = pytest.mark.skipif(not hasattr(os, "pipe") or sys.platform == "win32", reason="POSIX pipes")


def _into_closed_pipe(argv: list[str], *, unbuffered: bool) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:  # every print writes at once (the broken pipe is met inside the verb)
        env["PYTHONUNBUFFERED"] = "1"
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader has gone before the first line
    try:
        code = f"import sys; from him.cli.app import main; sys.exit(main({argv!r}))"
        return subprocess.run(
            [sys.executable, "-c", code],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            env=env,
        )
    finally:
        os.close(write_end)


@pytest.mark.parametrize("argv", [["motions"], ["experiment", "--help"], ["--help"]])
def test_a_closed_reader_ends_the_verb_quietly(argv):
    """Buffered output (a terminal user's pipe) meets the closed pipe when it is flushed."""
    done = _into_closed_pipe(argv, unbuffered=False)
    assert done.returncode == BROKEN_PIPE == 141
    assert done.stderr == ""  # no traceback, no "Exception ignored" at exit


def test_a_closed_reader_met_inside_the_verb_ends_it_quietly():
    done = _into_closed_pipe(["motions"], unbuffered=True)
    assert done.returncode == 141 and done.stderr == ""


def test_a_broken_pipe_elsewhere_is_an_error(monkeypatch, run_cli):
    def encoder_died(args):
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    monkeypatch.setattr("him.cli.app._cmd_motions", encoder_died)
    code, _, err = run_cli(["motions"])
    assert code == 2 and err == "him motions: error: [Errno 32] Broken pipe\n"
