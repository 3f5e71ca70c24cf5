"""Segmenter training: logs and checkpoint, --resume bit for bit, refusals, bad checkpoints."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from lacnet_fixtures import one_thread  # noqa: F401
from segment_fixtures import NO_AUGMENT, tiny_config, write_scenes

from amodal.segment import checkpoint
from amodal.segment.evaluate import visible_scores
from amodal.segment.predict import load_segmenter
from amodal.segment.train import train
from manifests.errors import InputError


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    return write_scenes(tmp_path_factory.mktemp("segtrain"), images=6)


def records(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


def losses(run: Path) -> list[tuple]:
    return [(r["step"], r["loss"], r["loss_mask"]) for r in records(run) if "loss" in r]


def test_training_writes_config_log_and_a_checkpoint_that_rebuilds(manifest, tmp_path):
    run = tmp_path / "run"
    path = train(tiny_config(manifest, run, steps=3, val_manifest=str(manifest), val_every=3, val_images=2))
    assert path == run / "checkpoint.pt"
    assert json.loads((run / "config.json").read_text())["min_size"] == 48
    logged = records(run)
    assert [r["step"] for r in logged] == [1, 2, 3, 3]
    assert {"loss_classifier", "loss_box_reg", "loss_mask", "loss_objectness", "loss_rpn_box_reg", "lr",
            "samples_per_s"} <= set(logged[0])
    assert logged[-1]["val"]["images"] == 2 and set(logged[-1]["val"]) >= {"f75", "overlap_f"}
    payload = checkpoint.load(path)
    assert payload["classes"] == ["box", "mug"] and payload["step"] == 3
    assert payload["backbone_init"] == "random" and payload["config"]["input"] == "rgbd"
    model, _ = checkpoint.load_model(path)
    assert model.backbone.body.conv1.in_channels == 4


def test_eighty_steps_learn_to_find_the_fixture_objects(manifest, tmp_path):
    scores = {}
    for steps in (1, 80):
        path = train(tiny_config(manifest, tmp_path / str(steps), steps=steps, **NO_AUGMENT))
        scores[steps] = visible_scores(load_segmenter(path, score_threshold=0.0), manifest)
    assert scores[1]["f75"] == 0.0 and scores[80]["f75"] >= 15, scores
    assert scores[80]["overlap_f"] > scores[1]["overlap_f"] + 8, scores


def test_resume_continues_bit_for_bit(manifest, tmp_path):
    train(tiny_config(manifest, tmp_path / "whole", steps=4))
    train(tiny_config(manifest, tmp_path / "split", steps=4), stop_after=3)
    assert checkpoint.load(tmp_path / "split" / "checkpoint.pt")["step"] == 3
    train(tiny_config(manifest, tmp_path / "split", steps=4, num_workers=1), resume=True)
    assert losses(tmp_path / "split") == losses(tmp_path / "whole")
    whole = checkpoint.load(tmp_path / "whole" / "checkpoint.pt")["model"]
    split = checkpoint.load(tmp_path / "split" / "checkpoint.pt")["model"]
    assert whole.keys() == split.keys() and all(torch.equal(whole[k], split[k]) for k in whole)


def test_refuses_reuse_changed_options_and_missing_checkpoint(manifest, tmp_path):
    run = tmp_path / "run"
    train(tiny_config(manifest, run, steps=1))
    with pytest.raises(InputError, match="already has a checkpoint"):
        train(tiny_config(manifest, run, steps=1))
    with pytest.raises(InputError, match="another config"):
        train(tiny_config(manifest, run, steps=2, lr=0.5), resume=True)
    with pytest.raises(InputError, match="no such checkpoint"):
        train(tiny_config(manifest, tmp_path / "none", steps=1), resume=True)


def test_bad_checkpoints_are_one_input_error_naming_the_file(manifest, tmp_path):
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint")
    foreign = tmp_path / "foreign.pt"
    torch.save({"format": "lacnet-checkpoint", "format_version": 1}, foreign)
    run = tmp_path / "run"
    train(tiny_config(manifest, run, steps=1))
    broken = tmp_path / "broken.pt"
    payload = checkpoint.load(run / "checkpoint.pt")
    payload["classes"] = ["only"]
    torch.save(payload, broken)
    for path, reason in ((tmp_path / "missing.pt", "no such checkpoint"), (garbage, "not a readable checkpoint"),
                         (foreign, "not a segmenter checkpoint"), (broken, "checkpoint does not fit its model config")):
        with pytest.raises(InputError, match=f"{path.name}: {reason}"):
            load_segmenter(path)
