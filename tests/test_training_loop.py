"""The one training loop (``lacnet.training``) under both models: a run stopped mid log window
resumes to what an uninterrupted one gives, a checkpoint in the layout the trainers wrote before
the shared loop still loads and resumes, the presets' config hashes are those of existing
checkpoints, and validation comes with its callable or not at all."""
from __future__ import annotations

import hashlib
import json
import shutil
from dataclasses import asdict
from pathlib import Path

import lacnet_fixtures
import pytest
import segment_fixtures
import torch
from lacnet_fixtures import one_thread  # noqa: F401

from amodal.evaluation.validation import instance_validation
from amodal.segment import checkpoint as segment_checkpoint
from amodal.segment.train import TrainConfig as SegmentConfig
from amodal.segment.train import train as train_segmenter
from lacnet import checkpoint as lacnet_checkpoint
from lacnet.run_checkpoint import LATER_OFF, config_hash
from lacnet.train import TrainConfig, train
from lacnet.training import LogWindow
from manifests.errors import ConfigError

STEPS, STOP, LOG_EVERY = 4, 2, 3     # the stop falls inside a log window


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("loop")
    return {"lacnet": lacnet_fixtures.write_synthetic(root / "lacnet", images=4),
            "segmenter": segment_fixtures.write_scenes(root / "segmenter", images=4)}


def run(model: str, data: dict, out: Path, **kw) -> Path:
    """Train ``model`` (lacnet / segmenter) on its tiny data for ``STEPS`` steps into ``out``."""
    if model == "lacnet":
        return train(lacnet_fixtures.tiny_config(data["lacnet"], out, steps=STEPS, log_every=LOG_EVERY), **kw)
    return train_segmenter(segment_fixtures.tiny_config(data["segmenter"], out, steps=STEPS, log_every=LOG_EVERY),
                           **kw)


def records(out: Path) -> list[dict]:
    """metrics.jsonl without the timing (wall-clock) field."""
    return [{k: v for k, v in json.loads(line).items() if k != "samples_per_s"}
            for line in (out / "metrics.jsonl").read_text().splitlines()]


def payload(path: Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=True)


def same_weights(a: Path, b: Path) -> bool:
    wa, wb = payload(a)["model"], payload(b)["model"]
    return wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)


def old_config_hash(config: dict) -> str:
    """config_hash as the trainers computed it before the shared loop (written out here), of ``config``
    as that code made it: without the options added since (``LATER_OFF``) where they are off."""
    config = {k: v for k, v in config.items() if not (k in LATER_OFF and v == LATER_OFF[k])}
    kept = {k: v for k, v in config.items() if k not in ("out", "num_workers", "manifest", "val_manifest")}
    return hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()


def old_layout(new: dict, model: str) -> dict:
    """The checkpoint dict exactly as ``lacnet.checkpoint.save`` / ``amodal.segment.checkpoint.save``
    wrote it before the shared loop, from the parts of ``new`` (LAC-Net's log window then had a
    field per loss term, ``amodal`` and ``visible``)."""
    state, window = new["train_state"], new["train_state"]["log_window"]
    if model == "lacnet":
        old_window = {"steps": window["steps"], "seconds": window["seconds"],
                      "amodal": window["sums"]["loss_amodal"], "visible": window["sums"]["loss_visible"]}
        return {"format": "lacnet-checkpoint", "format_version": 1, "config": new["config"],
                "config_hash": old_config_hash(new["config"]), "backbone_init": new["backbone_init"],
                "step": new["step"], "model": new["model"],
                "train_state": {"optimizer": state["optimizer"], "scheduler": state["scheduler"],
                                "scaler": state["scaler"], "rng": state["rng"], "log_window": old_window}}
    return {"format": "segmenter-checkpoint", "format_version": 1, "config": new["config"],
            "config_hash": old_config_hash(new["config"]), "classes": list(new["classes"]),
            "backbone_init": new["backbone_init"], "step": new["step"], "model": new["model"],
            "train_state": {"optimizer": state["optimizer"], "scheduler": state["scheduler"], "rng": state["rng"],
                            "log_window": {"steps": window["steps"], "seconds": window["seconds"],
                                           "sums": dict(window["sums"])}}}


@pytest.mark.parametrize("model", ["lacnet", "segmenter"])
def test_a_run_stopped_mid_window_or_from_an_old_checkpoint_resumes_to_the_uninterrupted_one(data, tmp_path, model):
    whole = run(model, data, tmp_path / "whole")
    stopped = run(model, data, tmp_path / "split", stop_after=STOP)
    new = payload(stopped)
    assert new["step"] == STOP and new["train_state"]["log_window"]["steps"] == STOP
    assert list(new) == list(old_layout(new, model)), "the payload's keys and their order as before"
    assert new["config_hash"] == old_config_hash(new["config"])
    shutil.copytree(tmp_path / "split", tmp_path / "old")
    torch.save(old_layout(new, model), tmp_path / "old" / "checkpoint.pt")

    run(model, data, tmp_path / "split", resume=True)
    assert records(tmp_path / "split") == records(tmp_path / "whole")
    assert [r["step"] for r in records(tmp_path / "whole")] == [3, 4]
    assert same_weights(whole, stopped)

    load_model = lacnet_checkpoint.load_model if model == "lacnet" else segment_checkpoint.load_model
    net, _ = load_model(tmp_path / "old" / "checkpoint.pt")
    assert all(torch.equal(v, new["model"][k]) for k, v in net.state_dict().items())
    resumed = run(model, data, tmp_path / "old", resume=True)
    assert records(tmp_path / "old") == records(tmp_path / "whole")
    assert same_weights(whole, resumed)


def test_an_old_lacnet_log_window_is_converted_and_a_new_one_kept():
    old = {"steps": 2, "seconds": 1.5, "amodal": 2.25, "visible": 1.0}
    terms = {"amodal": "loss_amodal", "visible": "loss_visible"}
    assert LogWindow.from_state(old, terms) == LogWindow(2, 1.5, {"loss_amodal": 2.25, "loss_visible": 1.0})
    new = asdict(LogWindow(1, 0.5, {"loss_mask": 0.25}))
    assert LogWindow.from_state(new, terms) == LogWindow(1, 0.5, {"loss_mask": 0.25})


# config_hash of each preset's config as the trainers computed it before the shared loop: a change
# means checkpoints made with the preset can no longer resume. The segmenter's cpu-small has its own
# since it drops the colour of half its images (grey 0.5): a new preset, whose old runs rerun.
PRESET_HASHES = {
    (TrainConfig, "paper"): "0ddcc666b498d1944bd19c48d17033e3f52cc5548508c06474385ff92bd5e54e",
    (TrainConfig, "cpu-small"): "03f4282f992018ef58a22a8d3e43653f4a2eb7bed4976940fe4174ed8004be14",
    (SegmentConfig, "cpu-small"): "76d3f24bb72df301c9dbda9d3db66a0ffeb65e3e7bff9a0ebde66b87643afdb1",
    (SegmentConfig, "resnet50-fpn"): "4409548b2aa0909c0aedaaea5129a7938296afc51db94d1688981dea59320bbe",
}


def test_the_presets_configs_hash_as_before():
    for (config_type, preset), expected in PRESET_HASHES.items():
        config = asdict(config_type.from_preset(preset, manifest="m", out="o"))
        assert (preset, config_hash(config)) == (preset, expected)
        assert config_hash(config) == old_config_hash(config)
    assert config_hash({"lr": 1.0, "grey": 0.0}) == config_hash({"lr": 1.0}) != config_hash({"lr": 1.0, "grey": 0.5})


def test_validation_needs_a_manifest_and_a_callable_together(data, tmp_path):
    config = lacnet_fixtures.tiny_config(data["lacnet"], tmp_path / "a", steps=1, val_manifest=str(data["lacnet"]))
    with pytest.raises(ConfigError, match="val_manifest=.*needs a validate callable"):
        train(config)
    plain = lacnet_fixtures.tiny_config(data["lacnet"], tmp_path / "b", steps=1)
    assert instance_validation(plain) is None
    with pytest.raises(ConfigError, match="val_manifest=None: a validate callable needs"):
        train(plain, validate=instance_validation(config))
    assert not (tmp_path / "a" / "checkpoint.pt").exists() and not (tmp_path / "b" / "checkpoint.pt").exists()
