"""Smoke and error-path tests of `amodal --help/--version`, `manifest info|validate|merge` and `show`."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from manifests_fixtures import random_sample

import manifests
from amodal.cli import main


@pytest.fixture()
def dataset(tmp_path):
    rng = np.random.default_rng(0)
    with manifests.Writer(tmp_path / "d", name="cli", producer={"tool": "test"}, shard_size=2) as w:
        for i in range(3):
            w.add(random_sample(rng, key=f"im{i}"), split="train" if i else "val")
    return tmp_path / "d"


def amodal_exe() -> str:
    exe = shutil.which("amodal", path=str(Path(sys.executable).parent))
    assert exe, "the amodal console script is not installed beside this python"
    return exe


def test_console_script_help_and_version():
    out = subprocess.run([amodal_exe(), "--help"], capture_output=True, text=True, check=True).stdout
    assert "manifest" in out and "show" in out
    out = subprocess.run([amodal_exe(), "--version"], capture_output=True, text=True, check=True).stdout
    assert out.startswith("amodal ")


def test_info_prints_counts_and_histogram(dataset, capsys):
    assert main(["manifest", "info", str(dataset)]) == 0
    out = capsys.readouterr().out
    assert "images 3, instances 12" in out and "train 2, val 1" in out and "64x48 (3)" in out
    assert main(["manifest", "info", str(dataset / "manifest.json"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert sum(info["occlusion_histogram"].values()) == 12 and info["shards"] == 2
    assert info == manifests.summary(dataset / "manifest.json")   # the command prints the library's summary


def test_validate_exit_codes(dataset, capsys):
    assert main(["manifest", "validate", str(dataset)]) == 0
    assert capsys.readouterr().out.strip().endswith("valid")
    shard = dataset / "shards/shard-00001.h5"
    data = bytearray(shard.read_bytes())
    data[-100] ^= 0xFF
    shard.write_bytes(bytes(data))
    assert main(["manifest", "validate", str(dataset)]) == 1
    assert "FAULT shards/shard-00001.h5: sha256 differs" in capsys.readouterr().out


def test_merge_and_show(dataset, tmp_path, capsys):
    rng = np.random.default_rng(1)
    with manifests.Writer(tmp_path / "e", name="e", producer={"tool": "other"}) as w:
        w.add(random_sample(rng, key="extra"), split="train")
    assert main(["manifest", "merge", str(dataset), str(tmp_path / "e"), "--out", str(tmp_path / "m")]) == 0
    assert len(manifests.load(tmp_path / "m", split="train")) == 3
    png = tmp_path / "show.png"
    assert main(["show", str(tmp_path / "m"), "--index", "3", "--out", str(png)]) == 0
    img = cv2.imread(str(png))
    assert img.shape == (48 + 22, 4 * 64, 3)
    assert "extra" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["manifest", "info", "{tmp}/nope"], "{tmp}/nope: no such manifest"),
    (["manifest", "validate", "{tmp}/bad.json"], "{tmp}/bad.json: not valid JSON"),
    (["show", "{d}", "--index", "7", "--out", "{tmp}/x.png"], "--index 7 out of range (3 images)"),
    (["show", "{d}", "--split", "test", "--out", "{tmp}/x.png"], "no split 'test'"),
    (["manifest", "merge", "{d}", "--out", "{d}"], "already holds a dataset"),
])
def test_bad_input_is_one_line_and_exit_2(dataset, tmp_path, argv, message):
    (tmp_path / "bad.json").write_text("{")
    argv = [a.format(tmp=tmp_path, d=dataset) for a in argv]
    proc = subprocess.run([amodal_exe(), *argv], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("amodal: error: ")
    assert message.format(tmp=tmp_path, d=dataset) in proc.stderr
    assert "Traceback" not in proc.stderr


def test_debug_shows_the_traceback(tmp_path):
    proc = subprocess.run([amodal_exe(), "--debug", "manifest", "info", str(tmp_path / "nope")],
                          capture_output=True, text=True)
    assert proc.returncode != 0 and "Traceback" in proc.stderr
