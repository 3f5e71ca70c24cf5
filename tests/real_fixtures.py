"""Tiny real-frame folders (the layout ``amodal convert rgbd-folder`` reads) written from toy scenes,
and a demo folder holding tiny LAC-Net and segmenter checkpoints."""
from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

import manifests
from datagen.toy_scenes import synthetic_sample

DEPTH_SCALE = 1e-3
LABELS_NOTE = "How the labels were made: drawn from the toy scenes' visible masks."


def toy_frames(count: int = 2, *, height: int = 72, width: int = 96, seed: int = 0) -> list[manifests.Sample]:
    """``count`` toy scenes (``datagen.toy_scenes``), keys ``frame0``, ``frame1``, ..."""
    rng = np.random.default_rng(seed)
    return [synthetic_sample(rng, height=height, width=width, key=f"frame{i}") for i in range(count)]


def label_map(sample: manifests.Sample) -> np.ndarray:
    """(H, W) uint8: 0 background, 1..N the instances with a visible pixel, in order."""
    labels = np.zeros(sample.visible_masks.shape[1:], dtype=np.uint8)
    shown = [m for m in sample.visible_masks if m.any()]
    for v, mask in enumerate(shown, start=1):
        labels[mask] = v
    return labels


def write_panel(root: Path, samples: list[manifests.Sample]) -> Path:
    """Write ``samples`` as a folder of frames: colour, depth (mm), label PNGs, ``panel.json`` and a
    README.md saying how the labels were made; returns ``root``."""
    root.mkdir(parents=True, exist_ok=True)
    table = {}
    for s in samples:
        cv2.imwrite(str(root / f"{s.key}_rgb.png"), s.rgb[:, :, ::-1])
        cv2.imwrite(str(root / f"{s.key}_depth.png"), np.rint(s.depth / DEPTH_SCALE).astype(np.uint16))
        cv2.imwrite(str(root / f"{s.key}_label.png"), label_map(s))
        K = s.K
        table[s.key] = {"K": [K[0, 0], K[1, 1], K[0, 2], K[1, 2]], "depth_scale": DEPTH_SCALE,
                        "source": "toy scene"}
    (root / "panel.json").write_text(json.dumps(table))
    (root / "README.md").write_text(f"# Toy panel\n\n{LABELS_NOTE}\nOne label per shape.\n\nNothing else.\n")
    return root


def write_demo(root: Path) -> Path:
    """A folder laid out as ``amodal demo``'s, with the quick demo's job record (``demo.json``) and
    2-step LAC-Net (``run/``) and segmenter (``segment/``) checkpoints trained on toy scenes;
    returns it."""
    import lacnet_fixtures
    import segment_fixtures

    from amodal.demo.job import claim, job_record
    from amodal.demo.plan import QUICK, QUICK_CHAIN
    from amodal.runtime import package_version
    from amodal.segment.train import train as train_segmenter
    from lacnet.train import train as train_lacnet
    claim(root, job_record(seed=0, quick=True, plan=QUICK, chain_plan=QUICK_CHAIN, version=package_version()))
    lacnet_data = lacnet_fixtures.write_synthetic(root / "data/lacnet", images=4)
    train_lacnet(lacnet_fixtures.tiny_config(lacnet_data, root / "run", steps=2))
    segment_data = segment_fixtures.write_scenes(root / "data/segment", images=4)
    train_segmenter(segment_fixtures.tiny_config(segment_data, root / "segment", steps=2))
    return root
