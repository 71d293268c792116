"""MP4 writing: frames round-trip, atomic output, clear errors on bad input, Ctrl-C keeps the video."""

from __future__ import annotations

import gc
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from him.errors import DataFormatError, InvalidInputError
from him.stream import DependencyNotInstalledError
from teleop.video import VideoWriter, read_video_frames

RED, BLUE = (200, 40, 40), (40, 60, 210)


def two_colour_frame(height: int = 120, width: int = 160, k: int = 0) -> np.ndarray:
    """Left half red, right half blue, with a small white square moving with ``k``."""
    f = np.empty((height, width, 3), np.uint8)
    f[:, : width // 2] = RED
    f[:, width // 2 :] = BLUE
    f[4:12, 4 + k % 20 : 12 + k % 20] = 255
    return f


def write_video(path: Path, n: int, **kwargs) -> VideoWriter:
    with VideoWriter(path, **kwargs) as video:
        for k in range(n):
            video.write(two_colour_frame(k=k))
    return video


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# -- round trip -----------------------------------------------------------------------------------
def test_frames_read_back_with_count_size_and_colours(tmp_path):
    path = tmp_path / "run.mp4"
    video = write_video(path, 30, fps=25)
    assert video.frames_written == 30 and video.path == path and video.closed
    assert video.size == (160, 120) and video.duration == pytest.approx(30 / 25)
    assert listing(tmp_path) == ["run.mp4"]  # no temporary file left
    frames = read_video_frames(path)
    assert frames.shape == (30, 120, 160, 3) and frames.dtype == np.uint8
    for frame in frames[[0, 15, 29]]:
        left, right = frame[20:, 10:70].reshape(-1, 3).mean(0), frame[20:, 90:150].reshape(-1, 3).mean(0)
        np.testing.assert_allclose(left, RED, atol=8)
        np.testing.assert_allclose(right, BLUE, atol=8)
    meta = next(imageio_ffmpeg.read_frames(str(path)))
    assert meta["fps"] == pytest.approx(25) and meta["codec"] == "h264"
    assert meta["pix_fmt"].startswith("yuv420p")
    data = path.read_bytes()
    assert data.index(b"moov") < data.index(b"mdat")  # +faststart: the index first, for streaming


def test_read_video_frames_stops_after_n(tmp_path):
    write_video(tmp_path / "a.mp4", 12)
    assert read_video_frames(tmp_path / "a.mp4", 5).shape == (5, 120, 160, 3)
    assert read_video_frames(tmp_path / "a.mp4", 0).shape == (0, 120, 160, 3)
    assert read_video_frames(tmp_path / "a.mp4", 100).shape[0] == 12


@pytest.mark.parametrize(("height", "width"), [(75, 101), (75, 100), (74, 101)])
def test_odd_frame_sizes_are_padded_to_even(tmp_path, height, width):
    path = tmp_path / "odd.mp4"
    frame = np.zeros((height, width, 3), np.uint8)
    frame[:, :] = (30, 200, 60)
    with VideoWriter(path, fps=10) as video:
        for _ in range(4):
            video.write(frame)
    assert video.size == (width, height)  # as given; the file holds the even size
    frames = read_video_frames(path)
    assert frames.shape == (4, height + height % 2, width + width % 2, 3)
    # The padding replicates the edge, so the padded row/column has the frame's colour, not black.
    np.testing.assert_allclose(frames[0, -1, -1].astype(float), (30, 200, 60), atol=12)


def test_size_argument_fixes_the_frame_size(tmp_path):
    with VideoWriter(tmp_path / "s.mp4", size=(160, 120)) as video:
        video.write(two_colour_frame())
        with pytest.raises(InvalidInputError, match=r"shape \(120, 161, 3\).*expected \(120, 160, 3\)"):
            video.write(np.zeros((120, 161, 3), np.uint8))
    assert read_video_frames(tmp_path / "s.mp4").shape == (1, 120, 160, 3)


def test_overwrite_replaces_atomically_and_the_old_file_stays_until_close(tmp_path):
    path = tmp_path / "out.mp4"
    path.write_bytes(b"old video")
    with VideoWriter(path, overwrite=True) as video:
        for k in range(5):
            video.write(two_colour_frame(k=k))
            assert path.read_bytes() == b"old video"
    assert read_video_frames(path).shape[0] == 5


def test_the_target_does_not_exist_while_writing(tmp_path):
    path = tmp_path / "live.mp4"
    with VideoWriter(path) as video:
        video.write(two_colour_frame())
        assert not path.exists()
        (tmp,) = [p for p in tmp_path.iterdir()]
        assert tmp.name.startswith(".live.") and tmp.parent == tmp_path  # same folder: rename is atomic
    assert listing(tmp_path) == ["live.mp4"]


# -- abort, exceptions and Ctrl-C -----------------------------------------------------------------
def test_abort_removes_the_temporary_file(tmp_path):
    video = VideoWriter(tmp_path / "a.mp4")
    for k in range(5):
        video.write(two_colour_frame(k=k))
    video.abort()
    video.abort()  # twice is harmless
    assert listing(tmp_path) == [] and video.closed


def test_an_exception_inside_with_aborts(tmp_path):
    with pytest.raises(RuntimeError, match="boom"), VideoWriter(tmp_path / "a.mp4") as video:
        video.write(two_colour_frame())
        raise RuntimeError("boom")
    assert listing(tmp_path) == []


def test_keyboard_interrupt_inside_with_keeps_a_playable_video_of_the_frames_so_far(tmp_path):
    path = tmp_path / "ctrl_c.mp4"
    with pytest.raises(KeyboardInterrupt), VideoWriter(path) as video:
        for k in range(100):
            if k == 12:
                raise KeyboardInterrupt
            video.write(two_colour_frame(k=k))
    assert video.frames_written == 12
    assert listing(tmp_path) == ["ctrl_c.mp4"]
    assert read_video_frames(path).shape == (12, 120, 160, 3)


def test_a_keyboard_interrupt_before_any_frame_leaves_nothing(tmp_path):
    with pytest.raises(KeyboardInterrupt), VideoWriter(tmp_path / "empty.mp4"):
        raise KeyboardInterrupt
    assert listing(tmp_path) == []


def test_close_without_frames_creates_nothing(tmp_path, caplog):
    VideoWriter(tmp_path / "none.mp4").close()
    assert listing(tmp_path) == []
    assert "no frame was written" in caplog.text


def test_a_dropped_writer_takes_its_temporary_file_with_it(tmp_path):
    video = VideoWriter(tmp_path / "dropped.mp4")
    video.write(two_colour_frame())
    del video
    gc.collect()
    assert listing(tmp_path) == []


CTRL_C_SCRIPT = """
import sys
import numpy as np
from teleop.video import VideoWriter

frame = np.zeros((480, 640, 3), np.uint8)  # large enough that ffmpeg's pipe is often full
frame[:, :320] = (200, 40, 40)
video = VideoWriter(sys.argv[1], fps=30)
try:
    with video:
        while True:
            video.write(frame)
            if video.frames_written == 10:
                print("ready", flush=True)
except KeyboardInterrupt:
    print(video.frames_written, flush=True)
"""


@pytest.mark.slow
def test_ctrl_c_from_the_terminal_finalises_the_video_so_far(tmp_path):
    """SIGINT to the whole foreground process group, as a terminal's Ctrl-C sends it.

    Most of the time goes into handing frames to ffmpeg, so the signal usually lands there: without
    holding it back until the frame is written, the interrupt kills ffmpeg and leaves no MP4 index.
    """
    path = tmp_path / "terminal.mp4"
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(CTRL_C_SCRIPT), str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, which receives the signal
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    n = int(out.strip().splitlines()[-1])
    assert n > 10
    assert listing(tmp_path) == ["terminal.mp4"]
    assert imageio_ffmpeg.count_frames_and_secs(str(path))[0] == n
    assert read_video_frames(path, 1).shape == (1, 480, 640, 3)


# -- bad input ------------------------------------------------------------------------------------
def test_a_folder_under_a_file_is_refused_and_nothing_is_left(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    for target in (tmp_path / "notes.txt" / "out.mp4", tmp_path / "notes.txt" / "sub" / "out.mp4"):
        with pytest.raises(InvalidInputError, match=r"cannot be written: '.*notes\.txt' is a file, not a"):
            VideoWriter(target)
    assert listing(tmp_path) == ["notes.txt"]


@pytest.mark.parametrize("folder", ["/proc", "/sys"])
def test_a_path_in_a_pseudo_file_system_is_refused(folder):
    target = Path(folder) / "him_video_test.mp4"
    with pytest.raises(InvalidInputError, match=rf"'{folder}/him_video_test\.mp4' cannot be written: cannot"):
        VideoWriter(target)
    assert not target.exists()


def test_a_missing_folder_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match=r"folder '.*missing' does not exist; create it first"):
        VideoWriter(tmp_path / "missing" / "out.mp4")
    assert listing(tmp_path) == []


def test_a_directory_path_is_refused(tmp_path):
    (tmp_path / "clips.mp4").mkdir()
    with pytest.raises(InvalidInputError, match=r"'.*clips\.mp4' is a directory"):
        VideoWriter(tmp_path / "clips.mp4")
    assert listing(tmp_path / "clips.mp4") == []


def test_an_existing_file_is_refused_without_overwrite(tmp_path):
    (tmp_path / "old.mp4").write_bytes(b"keep me")
    with pytest.raises(InvalidInputError, match=r"'.*old\.mp4' exists; pass overwrite=True"):
        VideoWriter(tmp_path / "old.mp4")
    assert listing(tmp_path) == ["old.mp4"] and (tmp_path / "old.mp4").read_bytes() == b"keep me"


@pytest.mark.parametrize("name", ["out.avi", "out.mp4.tmp", "out"])
def test_a_wrong_suffix_is_refused(tmp_path, name):
    with pytest.raises(InvalidInputError, match=r"has suffix '.*'; expected '\.mp4'"):
        VideoWriter(tmp_path / name)
    assert listing(tmp_path) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fps": 0}, r"fps must be in \[1, 240\]"),
        ({"fps": float("nan")}, r"fps must be in \[1, 240\]"),
        ({"fps": "30"}, r"fps must be a number"),
        ({"fps": True}, r"fps must be a number"),
        ({"crf": 60}, r"crf must be an integer in \[0, 51\], got 60"),
        ({"crf": 20.5}, r"crf must be an integer"),
        ({"preset": "quick"}, r"unknown preset 'quick'; expected one of: ultrafast, .*veryslow"),
        ({"size": (0, 10)}, r"size must be \(width, height\)"),
        ({"size": (640,)}, r"size must be \(width, height\)"),
    ],
)
def test_bad_options_are_refused_before_anything_is_written(tmp_path, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        VideoWriter(tmp_path / "o.mp4", **kwargs)
    assert listing(tmp_path) == []


def test_a_path_of_the_wrong_type_is_refused():
    with pytest.raises(InvalidInputError, match=r"video path must be a str or os\.PathLike, got int"):
        VideoWriter(123)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("frame", "match"),
    [
        (np.zeros((100, 160, 3), np.uint8), r"frame 1 has shape \(100, 160, 3\).*expected \(120, 160, 3\)"),
        (np.zeros((120, 160, 4), np.uint8), r"shape \(120, 160, 4\).*expected \(120, 160, 3\) uint8 RGB"),
        (np.zeros((120, 160), np.uint8), r"shape \(120, 160\) and dtype uint8; expected \(120, 160, 3\)"),
        (np.zeros((120, 160, 3)), r"dtype float64; expected .*\.astype\(np\.uint8\)"),
        (np.zeros((120, 160, 3), np.uint16), r"dtype uint16; expected \(120, 160, 3\) uint8"),
    ],
)
def test_frames_of_the_wrong_shape_or_dtype_are_refused_naming_both_shapes(tmp_path, frame, match):
    video = VideoWriter(tmp_path / "f.mp4")
    video.write(two_colour_frame())
    with pytest.raises(InvalidInputError, match=match):
        video.write(frame)
    video.write(two_colour_frame())  # a refused frame leaves the writer usable
    video.close()
    assert read_video_frames(tmp_path / "f.mp4").shape[0] == 2


def test_a_bad_first_frame_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match=r"frame 0 has shape \(0, 160, 3\).*expected \(H, W, 3\)"):
        with VideoWriter(tmp_path / "z.mp4") as video:
            video.write(np.zeros((0, 160, 3), np.uint8))
    assert listing(tmp_path) == []


def test_write_after_close_is_refused(tmp_path):
    video = write_video(tmp_path / "c.mp4", 2)
    with pytest.raises(InvalidInputError, match="write\\(\\) on a closed VideoWriter"):
        video.write(two_colour_frame())


def test_reading_a_missing_or_broken_video_names_it(tmp_path):
    with pytest.raises(DataFormatError, match=r"video '.*nothing\.mp4' does not exist"):
        read_video_frames(tmp_path / "nothing.mp4")
    (tmp_path / "text.mp4").write_text("not a video")
    with pytest.raises(DataFormatError, match=r"'.*text\.mp4' is not a readable video"):
        read_video_frames(tmp_path / "text.mp4")
    with pytest.raises(InvalidInputError, match=r"n must be an integer ≥ 0 or None, got -1"):
        read_video_frames(tmp_path / "text.mp4", -1)


def test_a_missing_imageio_ffmpeg_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # makes the import fail
    with pytest.raises(
        DependencyNotInstalledError, match=r'needs imageio-ffmpeg.*pip install "imageio-ffmpeg>=0.5.1"'
    ):
        VideoWriter(tmp_path / "v.mp4")
    assert listing(tmp_path) == []


def test_a_missing_ffmpeg_binary_is_reported(tmp_path, monkeypatch):
    def no_binary():
        raise RuntimeError("No ffmpeg exe could be found")

    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", no_binary)
    with pytest.raises(DependencyNotInstalledError, match=r"no ffmpeg executable.*IMAGEIO_FFMPEG_EXE"):
        VideoWriter(tmp_path / "v.mp4")
    assert listing(tmp_path) == []


def test_sigterm_is_held_while_a_frame_is_written_and_delivered_after():
    # A verb raises SIGTERM as an interrupt; raised inside ffmpeg's frame writer it would kill ffmpeg
    # before the MP4 index is written, so the writer holds it like Ctrl-C.
    import os
    import signal

    from teleop.video_support import sigint_held as _sigint_held

    events = []

    def handler(signum, frame):
        events.append("handled")
        raise RuntimeError("terminated")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        with pytest.raises(RuntimeError, match="terminated"):
            with _sigint_held():
                os.kill(os.getpid(), signal.SIGTERM)
                events.append("block finished")
        assert events == ["block finished", "handled"]
    finally:
        signal.signal(signal.SIGTERM, previous)
