"""The registries of baselines, visible-source kinds and predictor kinds: what a plug-in registers
from outside, ``amodal eval`` (and ``amodal grasp``) accept and list in their --help."""
import json

import numpy as np
import pytest
from eval_fixtures import hand_sample, random_sample, write_manifest
from scipy import ndimage

from amodal.cli import main
from amodal.evaluation import evaluate
from amodal.evaluation.baselines import BASELINES, honest_baselines
from amodal.evaluation.detections import ground_truth
from amodal.predictors import PREDICTOR_KINDS, PredictorKind
from amodal.visible_sources import VISIBLE_KINDS, Spec, VisibleKind, resolve_visible
from manifests.errors import InputError


@pytest.fixture(scope="module")
def manifest(tmp_path_factory):
    return write_manifest(tmp_path_factory.mktemp("registries"), {"test": [hand_sample(), random_sample(0)]})


def grown(sample, visible_masks):
    """Amodal = each visible mask grown by one pixel. Nothing else."""
    return np.stack([ndimage.binary_dilation(m) for m in visible_masks]) if len(visible_masks) else visible_masks


@pytest.fixture
def grown_baseline():
    BASELINES.register("grown", grown)
    yield
    BASELINES.unregister("grown")


def first(spec: Spec):
    """A toy visible source kind ``first:N``: the first N ground-truth visible masks of an image."""
    if not spec.rest.isdigit():
        raise spec.error(f"N {spec.rest!r} is not a whole number")
    n = int(spec.rest)
    return lambda sample: ground_truth(sample).take(np.arange(min(n, len(sample))))


@pytest.fixture
def first_kind():
    VISIBLE_KINDS.register("first", VisibleKind("first:N", "the first N ground-truth visible masks", first))
    yield
    VISIBLE_KINDS.unregister("first")


def help_text(argv, capsys) -> str:
    with pytest.raises(SystemExit):
        main([*argv, "--help"])
    return " ".join(capsys.readouterr().out.split())


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("amodal: error: ")
    return err[0]


def test_a_registered_baseline_is_a_method_of_eval_listed_in_its_help(manifest, grown_baseline, tmp_path, capsys):
    assert "gt-amodal (amodal = the sample's ground truth" in help_text(["eval"], capsys)
    assert "grown (amodal = each visible mask grown by one pixel)" in help_text(["eval"], capsys)
    assert "grown (amodal = each visible mask grown by one pixel)" in help_text(["grasp", "points"], capsys)
    out = tmp_path / "grown.json"
    assert main(["eval", str(manifest), "--method", "grown", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["settings"]["method"] == "grown"
    assert report["instance"]["miou_full"] == pytest.approx(evaluate(manifest, grown)["instance"]["miou_full"])
    assert report["instance"]["miou_full"] != pytest.approx(evaluate(manifest, BASELINES["visible"])["instance"]
                                                             ["miou_full"])
    assert honest_baselines() == ["visible", "convex-hull", "convex-hull-depth", "convex-hull-depth-5mm", "grown"]


def test_an_unregistered_baseline_is_refused_and_gone_from_the_help(manifest, capsys):
    assert "grown" not in help_text(["eval"], capsys)
    assert honest_baselines() == ["visible", "convex-hull", "convex-hull-depth", "convex-hull-depth-5mm"]
    assert main(["eval", str(manifest), "--method", "grown"]) == 2
    assert ("--method 'grown': neither a baseline (visible, convex-hull, convex-hull-depth, "
            "convex-hull-depth-5mm, gt-amodal) nor an existing LAC-Net checkpoint file") in one_error_line(capsys)


def test_a_registered_visible_kind_feeds_eval_and_is_in_its_help(manifest, first_kind, tmp_path, capsys):
    assert "first:N (the first N ground-truth visible masks)" in help_text(["eval"], capsys)
    out = tmp_path / "first.json"
    assert main(["eval", str(manifest), "--method", "gt-amodal", "--visible", "first:1", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["settings"]["visible"] == "first:1"
    every = evaluate(manifest, BASELINES["gt-amodal"])["instance"]["miou_full"]
    assert every == pytest.approx(100.0) and report["instance"]["miou_full"] < every  # the missed ones score 0
    assert main(["eval", str(manifest), "--method", "visible", "--visible", "first:x"]) == 2
    assert "--visible 'first:x': N 'x' is not a whole number" in one_error_line(capsys)


def test_an_unknown_spec_names_every_kind(first_kind):
    with pytest.raises(InputError, match=r"neither gt, segmenter:CKPT, .*coco:RESULTS.json,gt=GT\[,min-score=S\], "
                                        r"first:N nor an existing detections file"):
        resolve_visible("nope:1")


def test_a_registered_predictor_kind_is_resolved_by_name(manifest, tmp_path, capsys):
    kind = PredictorKind("a name 'hull:ANY'", lambda name: name.startswith("hull:"),
                         lambda name, options: BASELINES["convex-hull"])
    PREDICTOR_KINDS.register("hull", kind)
    try:
        assert help_text(["eval"], capsys).count("an existing LAC-Net checkpoint file, a name 'hull:ANY', or a "
                                                 "baseline:") == 1
        assert main(["eval", str(manifest), "--method", "hull:x", "--out", str(tmp_path / "h.json")]) == 0
        hull = evaluate(manifest, BASELINES["convex-hull"])["instance"]["miou_full"]
        assert json.loads((tmp_path / "h.json").read_text())["instance"]["miou_full"] == pytest.approx(hull)
        assert main(["eval", str(manifest), "--method", "other"]) == 2
        assert "nor an existing LAC-Net checkpoint file nor a name 'hull:ANY'" in one_error_line(capsys)
    finally:
        PREDICTOR_KINDS.unregister("hull")
