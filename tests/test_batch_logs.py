"""Logs a batch job can read: real commands with stderr in a file leave progress lines there, a
terminal still gets tqdm's bar, and pybullet's build-time line reaches neither stream."""
from __future__ import annotations

import fcntl
import io
import logging
import os
import pty
import re
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest
from grasp_fixtures import box_sample, write_manifest

from manifests.errors import ConfigError
from manifests.progress import INTERVAL_ENV, LINES_ENV, log_interval, progress, progress_line

ROOT = Path(__file__).resolve().parents[1]
BANNER = "pybullet build time"
LINE = re.compile(r"^(\S+): (\d+)/(\d+) \((\d+)%\)(, \S+ scene/s)?(, ETA \d\d:\d\d)?$")


def amodal(args: list[str], log: Path, **env: str) -> str:
    """Run ``amodal ARGS`` with stderr written to the file ``log``; returns its stdout."""
    with open(log, "w") as err:
        done = subprocess.run([sys.executable, "-m", "amodal", *args], cwd=ROOT, stdout=subprocess.PIPE,
                              stderr=err, text=True, env=dict(os.environ, **env))
    assert done.returncode == 0, log.read_text()
    return done.stdout


def test_generate_logs_progress_lines_and_no_pybullet_line(tmp_path):
    out, log = tmp_path / "scenes", tmp_path / "generate.log"
    stdout = amodal(["generate", "--out", str(out), "--scenes", "3", "--views", "1", "--width", "64",
                     "--height", "48", "--shard-scenes", "1", "--objects-per-scene", "2:3", "--workers", "2",
                     "--cache", str(tmp_path / "cache")], log, **{INTERVAL_ENV: "0"})
    lines = log.read_text().splitlines()
    assert BANNER not in stdout and not any(BANNER in line for line in lines)
    assert stdout.startswith(f"wrote {out / 'manifest.json'}")
    progress = [m.groups() for m in map(LINE.match, lines) if m]
    assert [(name, int(done), int(total)) for name, done, total, *_ in progress] == \
        [("scenes", n, 3) for n in range(4)]
    assert all(rate and eta for *_, rate, eta in progress[1:-1]) and progress[-1][4]


def test_grasp_replay_prints_no_pybullet_line(tmp_path):
    manifest = write_manifest(tmp_path / "boxes", [box_sample(tmp_path, key="box0")], objects_dir=tmp_path / "objects")
    log = tmp_path / "replay.log"
    stdout = amodal(["grasp", "replay", str(manifest), "--masks", "gt-amodal"], log,
                    AMODAL_CACHE=str(tmp_path / "cache"))
    assert "| **total** | 1 | 0 | 0 | 1 |" in stdout
    assert BANNER not in stdout and BANNER not in log.read_text()
    assert re.search(r"^grasp trials: 1/1 \(100%\)", log.read_text(), re.MULTILINE)


def test_a_stage_process_imports_its_call_after_the_quiet_set_up():
    code = ("from amodal.runtime import in_stage_process, set_up_process; set_up_process(20)\n"
            "from datagen.pipeline import _describe  # imports pybullet, quietly here\n"
            "if __name__ == '__main__': print(in_stage_process(_describe, {'scene': 7}))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout == "scene 7\n", done.stderr
    assert BANNER not in done.stderr, "the child unpickled the call before its set-up"


def _read(fd: int) -> bytes:
    """The next bytes a terminal's other end shows, b"" once its writer has gone (EIO on Linux)."""
    try:
        return os.read(fd, 4096)
    except OSError:
        return b""


def _on_a_terminal(**env: str) -> str:
    """What a three-step progress loop run in a child process with stderr on a terminal shows."""
    main, child = pty.openpty()
    fcntl.ioctl(child, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # 24 rows of 100 columns
    code = ("import logging, sys; logging.basicConfig(level=logging.INFO, stream=sys.stderr); "
            "from manifests.progress import progress\nfor _ in progress(range(3), desc='steps', unit='step'): pass")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, stderr=child,
                          env=dict(os.environ, **{INTERVAL_ENV: "0"}, **env))
    os.close(child)
    chunks = []
    while chunk := _read(main):
        chunks.append(chunk)
    os.close(main)
    assert done.returncode == 0
    return b"".join(chunks).decode()


def test_a_terminal_still_gets_the_bar_unless_lines_are_asked_for():
    """On a terminal the same loop draws tqdm's bar (carriage returns, a bar, rate), not log lines;
    with AMODAL_PROGRESS_LINES=1 (a process beside another's bar) it logs lines there too."""
    text = _on_a_terminal()
    assert "\r" in text and re.search(r"steps: 100%\|█+\| 3/3 \[", text), text
    assert "INFO" not in text
    lines = _on_a_terminal(**{LINES_ENV: "1"})
    assert "steps: 0/3 (0%)" in lines and "steps: 3/3 (100%)" in lines and "|" not in lines, lines


def test_lines_come_at_most_once_per_interval(monkeypatch, caplog):
    """Within one interval only the first and the last line are logged, postfix updates included."""
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    monkeypatch.setenv(INTERVAL_ENV, "3600")
    with caplog.at_level(logging.INFO, logger="manifests.progress"):
        bar = progress(None, total=50, desc="train", unit="step")
        for step in range(50):
            bar.update()
            bar.set_postfix_str(f"loss={1 / (step + 1):.2f}")
        bar.close()
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 2 and lines[0] == "train: 0/50 (0%)"
    assert lines[1].startswith("train: 50/50 (100%), ") and lines[1].endswith(" step/s, loss=0.02")
    assert sys.stderr.getvalue() == ""


def test_the_line_format_and_a_bad_interval(monkeypatch):
    state = {"n": 12, "total": 40, "unit": "scene", "elapsed": 20.0, "rate": None, "initial": 2,
             "postfix": "", "prefix": "generate"}
    assert progress_line(state) == "generate: 12/40 (30%), 0.5 scene/s, ETA 00:56"
    assert progress_line({**state, "n": 40, "postfix": "loss=0.3"}) == "generate: 40/40 (100%), 1.9 scene/s, loss=0.3"
    monkeypatch.setenv(INTERVAL_ENV, "2.5")
    assert log_interval() == 2.5
    monkeypatch.setenv(INTERVAL_ENV, "soon")
    with pytest.raises(ConfigError, match=INTERVAL_ENV):
        log_interval()
