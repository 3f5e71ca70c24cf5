"""Training: the loss falls, --resume is bit for bit, 2 DDP processes match 1, the CLI wiring."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from lacnet_fixtures import one_thread, tiny_config, write_synthetic  # noqa: F401

from amodal.cli import main
from amodal.evaluation.validation import instance_scores, instance_validation
from lacnet import checkpoint
from lacnet.model import LACNet
from lacnet.predict import CheckpointPredictor
from lacnet.schedule import warmup_linear
from lacnet.train import train
from lacnet.training import amp_settings, cpu_has_bf16

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    return write_synthetic(tmp_path_factory.mktemp("train"), images=8, val_images=2)


def losses(run: Path) -> list[tuple[int, float]]:
    records = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    return [(r["step"], r["loss"]) for r in records if "loss" in r]


def model_state(run: Path) -> dict[str, torch.Tensor]:
    return checkpoint.load(run / "checkpoint.pt")["model"]


def cli_train(manifest: Path, out: Path, *extra: str) -> int:
    return main(["train", str(manifest), "--preset", "cpu-small", "--size", "32",
                 "--batch-size", "4", "--steps", "6", "--warmup-steps", "2", "--log-every", "1",
                 "--out", str(out), *extra])


def test_a_few_steps_reduce_the_loss(manifest, tmp_path):
    config = tiny_config(manifest, tmp_path / "run", steps=16, lr=2e-3, val_manifest=str(manifest),
                         val_every=16)
    train(config, validate=instance_validation(config))
    seq = [loss for _, loss in losses(tmp_path / "run")]
    assert len(seq) == 16
    assert sum(seq[-4:]) / 4 < 0.8 * sum(seq[:4]) / 4
    records = (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()
    val = json.loads(records[-1])["val"]
    torch.manual_seed(config.seed)
    untrained = LACNet(modality=config.modality, fusion=config.fusion, backbone=config.backbone,
                       mask_scales=config.mask_scales, upsample=config.upsample,
                       depth_backbone=config.depth_backbone, layer4_stride=config.layer4_stride)
    before = instance_scores(CheckpointPredictor(untrained.eval(), size=config.size, union_visible=config.union_visible,
                                                 flip_average=config.flip_average),
                             config.val_manifest, config.val_split, images=config.val_images)
    assert val["instances"] == before["instances"] > 0
    assert val["miou_full"] > before["miou_full"] + 5, (val, before)
    assert json.loads((tmp_path / "run" / "config.json").read_text())["size"] == 32


def test_resume_continues_bit_for_bit(manifest, tmp_path):
    assert cli_train(manifest, tmp_path / "whole", "--workers", "0") == 0
    assert cli_train(manifest, tmp_path / "split", "--stop-after", "4") == 0
    assert [s for s, _ in losses(tmp_path / "split")] == [1, 2, 3, 4]
    assert checkpoint.load(tmp_path / "split" / "checkpoint.pt")["step"] == 4
    assert cli_train(manifest, tmp_path / "split", "--resume", "--workers", "1") == 0
    assert losses(tmp_path / "split") == losses(tmp_path / "whole")
    whole, split = model_state(tmp_path / "whole"), model_state(tmp_path / "split")
    assert all(torch.equal(whole[k], split[k]) for k in whole)


def test_cli_refuses_reuse_changed_options_and_bad_batches(manifest, tmp_path, capsys):
    run = tmp_path / "run"
    assert cli_train(manifest, run, "--steps", "1") == 0
    assert cli_train(manifest, run, "--steps", "1") == 2
    assert "already has a checkpoint" in capsys.readouterr().err
    assert cli_train(manifest, run, "--steps", "1", "--resume", "--lr", "0.1") == 2
    assert "another config" in capsys.readouterr().err
    assert cli_train(manifest, tmp_path / "b", "--micro-batch", "3") == 2
    assert "micro-batch 3" in capsys.readouterr().err
    assert cli_train(manifest, tmp_path / "c", "--resume") == 2
    assert "no such checkpoint" in capsys.readouterr().err


def test_every_train_option_reaches_its_config_field(tmp_path, capsys):
    import dataclasses

    from amodal.cli import build_parser
    from lacnet.train import TrainConfig
    argv = ["train", "m", "--out", "o", "--preset", "cpu-small", "--mask-scales", "off",
            "--union-visible", "off", "--flip-average", "on", "--workers", "3", "--no-amp", "--lr", "0.5"]
    args = build_parser().parse_args(argv)
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    options = set(vars(args)) - {"command", "debug", "func", "resume", "stop_after", "manifest_option",
                                 "dataset_required"}
    assert options <= fields, f"options without a TrainConfig field: {sorted(options - fields)}"
    assert len(options) > 25
    values = {k: v for k, v in vars(args).items() if k in fields}
    config = TrainConfig.from_preset(values.pop("preset"), **values)
    assert (config.mask_scales, config.union_visible, config.flip_average) == (False, False, True)
    assert (config.num_workers, config.amp, config.lr, config.size) == (3, False, 0.5, 96)
    with pytest.raises(SystemExit):
        build_parser().parse_args(argv[:6] + ["--mask-scales", "yes"])
    assert "expected on or off, got 'yes'" in capsys.readouterr().err


def test_two_ddp_processes_match_one_process_with_the_same_global_batch(manifest, tmp_path):
    # Each DDP rank computes with 1 thread; so does the reference (Adam's first steps amplify
    # the last-bit differences that another thread count gives).
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        train(tiny_config(manifest, tmp_path / "one", steps=3, micro_batch=2))
    finally:
        torch.set_num_threads(threads)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node", "2",
           "-m", "amodal", "train", str(manifest), "--preset", "cpu-small",
           "--size", "32", "--batch-size", "4", "--steps", "3", "--warmup-steps", "2",
           "--log-every", "1", "--workers", "0", "--out", str(tmp_path / "two")]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    one, two = losses(tmp_path / "one"), losses(tmp_path / "two")
    assert [s for s, _ in one] == [s for s, _ in two] == [1, 2, 3]
    for (_, a), (_, b) in zip(one, two):
        assert a == pytest.approx(b, rel=1e-6)
    a, b = model_state(tmp_path / "one"), model_state(tmp_path / "two")
    # batch-norm running statistics follow rank 0's micro-batches under DDP: not compared
    params = [k for k in a if "running" not in k and "num_batches" not in k]
    for k in params:
        torch.testing.assert_close(a[k], b[k])


def test_schedule_warms_up_then_decays_linearly_and_amp_needs_native_bf16_on_cpu():
    factor = warmup_linear(2, 6)
    assert [factor(s) for s in range(6)] == [0.5, 1.0, 1.0, 0.75, 0.5, 0.25]
    assert amp_settings(torch.device("cpu"), True) == ((torch.bfloat16 if cpu_has_bf16() else None), False)
    assert amp_settings(torch.device("cpu"), False) == (None, False)
