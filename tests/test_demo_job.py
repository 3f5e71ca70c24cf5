"""A demo folder holds one job: ``amodal.demo.job`` records it, refuses another job with the
fields that differ, adds each stage's minutes up over runs, and estimates the time left."""
import hashlib
import json
import logging
from dataclasses import replace

import pytest

from amodal.demo.job import (
    JOB_NAME,
    RECIPE_FIELDS,
    StageClock,
    claim,
    job_record,
    lacnet_depth_cut,
    last_rate,
    read_job,
    recipe_hash,
    watch_training,
)
from amodal.demo.plan import FULL, FULL_CHAIN, FULL_ESTIMATE, QUICK, QUICK_CHAIN
from manifests.errors import InputError


def record(**changes) -> dict:
    fields = {"seed": 0, "quick": True, "plan": QUICK, "chain_plan": QUICK_CHAIN, "version": "1.0"} | changes
    return job_record(**fields)


def test_the_same_job_resumes_and_any_other_is_refused_naming_what_differs(tmp_path):
    out = tmp_path / "demo"
    out.mkdir()
    claim(out, record())
    claim(out, record())
    assert json.loads((out / JOB_NAME).read_text())["seed"] == 0
    cases = {"seed: 0 -> 2": record(seed=2),
             "quick: True -> False": record(quick=False, plan=FULL, chain_plan=FULL_CHAIN),
             "plan.steps: 4 -> 5": record(plan=replace(QUICK, steps=5)),
             "version: '1.0' -> '1.1'": record(version="1.1")}
    for differs, other in cases.items():
        with pytest.raises(InputError, match="holds a different demo job") as err:
            claim(out, other)
        assert differs in str(err.value) and str(out) in str(err.value)


def test_a_folder_with_other_files_or_a_file_is_refused(tmp_path):
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="no demo record"):
        claim(tmp_path / "used", record())
    (tmp_path / "plain").write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        claim(tmp_path / "plain", record())
    assert not (tmp_path / "used" / JOB_NAME).exists()


def test_the_job_record_names_the_presets_options():
    rec = record()
    assert rec["lacnet_preset"]["name"] == "cpu-small" and "depth_backbone" in rec["lacnet_preset"]
    assert rec["segmenter_preset"]["name"] == "cpu-small"


def test_stage_minutes_add_up_over_runs(tmp_path, monkeypatch):
    now = [0.0]
    monkeypatch.setattr("amodal.demo.job.time.monotonic", lambda: now[0])
    for took in (60.0, 30.0):
        clock = StageClock(tmp_path)
        clock.stage("[1/2] first")
        now[0] += took
        clock.stage("[2/2] second")
        now[0] += 6.0
        clock.done()
    assert json.loads((tmp_path / "stages.json").read_text()) == {"[1/2]": 1.5, "[2/2]": 0.2}


def test_the_estimate_counts_training_left_and_the_later_stages(tmp_path, caplog):
    metrics = tmp_path / "metrics.jsonl"
    assert last_rate(metrics) is None
    metrics.write_text(json.dumps({"step": 90, "samples_per_s": 6.0}) + "\n" +
                       json.dumps({"step": 100, "samples_per_s": 10.0}) + "\n" +
                       json.dumps({"step": 100, "val": {"miou_full": 1.0}}) + "\n{broken")
    assert last_rate(metrics) == (100, 8.0), "the last step, the mean rate"
    with caplog.at_level(logging.INFO, logger="amodal.demo.job"):
        stop = watch_training(metrics, steps=580, batch_size=16, rest=lambda rate: 32.0 / rate, after_s=0.0)
        for _ in range(100):
            if "left in the whole demo" in caplog.text:
                break
            stop.wait(0.05)
        stop.set()
    # (580 - 100) steps x 16 crops / 8 crops/s = 16 min of training, 4 min after it
    assert "about 20 min left in the whole demo (training 16, later stages 4" in caplog.text


def test_later_stages_scale_with_the_training_rate():
    rate, minutes = FULL_ESTIMATE.reference_rate, FULL_ESTIMATE.later_minutes
    assert FULL_ESTIMATE.later(rate) == pytest.approx(minutes)
    assert FULL_ESTIMATE.later(rate / 2) == pytest.approx(2 * minutes)


def changed(value):
    """Another value of the same kind, for the recipe test."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, (int, float)):
        return value + 1
    if isinstance(value, str):
        return value + "-other"
    if isinstance(value, (list, tuple)):
        return [*value, value[-1] if value else 1]
    return None if value is not None else 1


def test_the_recipe_hash_changes_with_every_preset_plan_and_prediction_option_but_not_the_seed():
    base = record()
    frozen = recipe_hash(base)
    assert len(frozen) == 12 and recipe_hash(record(seed=7)) == frozen
    assert recipe_hash(json.loads(json.dumps(base))) == frozen, "the hash of the written record is the same"
    assert set(base["prediction"]) == {"crop_box", "grasp_flip_average", "segmenter_score_threshold",
                                       "lacnet_depth_cut"}
    assert lacnet_depth_cut(base) and not lacnet_depth_cut({k: v for k, v in base.items() if k != "prediction"})
    tried = 0
    for part in ("lacnet_preset", "segmenter_preset", "plan", "chain_plan", "prediction", "generator"):
        for name, value in base[part].items():
            other = json.loads(json.dumps(base))
            other[part][name] = changed(value)
            assert recipe_hash(other) != frozen, f"{part}.{name}"
            tried += 1
    assert tried > 50
    older = {k: v for k, v in base.items() if k != "generator"}
    assert recipe_hash(older) == hashlib.sha256(json.dumps({k: older.get(k) for k in RECIPE_FIELDS},
                                                           sort_keys=True).encode()).hexdigest()[:12], \
        "a record made before the generator's defaults were recorded keeps its hash"
    assert recipe_hash(record(quick=False, plan=FULL, chain_plan=FULL_CHAIN)) != frozen


def test_a_folder_without_a_readable_job_record_is_an_input_error_naming_the_file(tmp_path):
    with pytest.raises(InputError, match=f"{tmp_path / JOB_NAME}: no readable demo record"):
        read_job(tmp_path)
    (tmp_path / JOB_NAME).write_text("{not json")
    with pytest.raises(InputError, match="no readable demo record"):
        read_job(tmp_path)
    claim(tmp_path / "new", record())
    assert read_job(tmp_path / "new")["seed"] == 0


def test_more_segmenter_steps_are_planned_and_lengthen_the_estimate_in_proportion_fewer_save_nothing():
    from amodal.demo.plan import segmenter_steps, with_segmenter_steps
    assert with_segmenter_steps(FULL_CHAIN, FULL_ESTIMATE, None) == (FULL_CHAIN, FULL_ESTIMATE)
    planned = segmenter_steps(FULL_CHAIN)
    chain, estimate = with_segmenter_steps(FULL_CHAIN, FULL_ESTIMATE, 3 * planned)
    assert chain == replace(FULL_CHAIN, segment_steps=3 * planned)
    assert estimate.later_minutes == pytest.approx(FULL_ESTIMATE.later_minutes + 2 * FULL_ESTIMATE.segmenter_minutes)
    chain, estimate = with_segmenter_steps(FULL_CHAIN, FULL_ESTIMATE, planned // 2)
    assert (chain.segment_steps, estimate) == (planned // 2, FULL_ESTIMATE), "it trains beside LAC-Net"
    chain, _ = with_segmenter_steps(QUICK_CHAIN, FULL_ESTIMATE, 4)
    assert chain.segment_steps == 4, "the quick plan's own steps are the ones replaced"


def test_a_demo_with_no_segmenter_steps_is_refused_before_any_stage(tmp_path, capsys):
    from amodal.cli import main
    with pytest.raises(SystemExit) as exit_:
        main(["demo", "--out", str(tmp_path / "demo"), "--segmenter-steps", "0"])
    assert exit_.value.code == 2 and "--segmenter-steps: must be >= 1, got 0" in capsys.readouterr().err
    assert not (tmp_path / "demo").exists()


def test_a_demo_with_an_impossible_object_size_is_refused_before_any_stage(tmp_path, capsys):
    from amodal.cli import main
    with pytest.raises(SystemExit) as exit_:
        main(["demo", "--out", str(tmp_path / "demo"), "--quick", "--object-size", "1.5:1"])
    assert exit_.value.code == 2 and "LO must not exceed HI" in capsys.readouterr().err
    assert main(["demo", "--out", str(tmp_path / "demo"), "--quick", "--object-size", "0.1:1"]) == 2
    assert "object_size" in capsys.readouterr().err
    assert not (tmp_path / "demo").exists()
