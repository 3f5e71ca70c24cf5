"""``amodal browse``: the site's files and data, rebuilds that redraw only what changed, the same
bytes for any number of workers, and bad input refused in one line naming the file (exit 2)."""
import json
import re
import shutil
from pathlib import Path

import pytest
from browse_fixtures import make_inputs
from datagen_fixtures import cache_dir  # noqa: F401
from eval_fixtures import random_sample

import manifests
from amodal.browse import SiteConfig, build_site
from amodal.browse.pictures import mask_runs, thumbnail
from amodal.cli import main


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, cache_dir):  # noqa: F811
    return make_inputs(tmp_path_factory.mktemp("browse"), cache_dir)


def tree(root: Path) -> dict[str, bytes]:
    """Every file of a site by its relative path (build records left out: they hold no picture)."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def page_data(site: Path, key: str) -> dict:
    text = (site / "pages" / f"{key}.html").read_text()
    return json.loads(re.search(r'<script type="application/json" id="page-data">(.*?)</script>', text).group(1))


def index_data(site: Path) -> dict:
    text = (site / "data" / "index.js").read_text()
    data = json.loads(text[len("window.BROWSE_INDEX = "):].rstrip().rstrip(";"))
    return {**data, "rows": [dict(zip(data["fields"], row)) for row in data["rows"]]}


def test_browse_builds_every_page_with_the_results(inputs, tmp_path, capsys):
    site = tmp_path / "site"
    assert main(["browse", str(inputs.dataset), "--out", str(site), "--eval", str(inputs.report),
                 "--grasp", str(inputs.grasp)]) == 0
    assert "wrote" in capsys.readouterr().out
    ds = manifests.load(inputs.dataset)
    for name in ("index.html", "instances.html", "assets/site.css", "assets/index.js", "assets/image.js",
                 "data/index.js", "data/instances.js"):
        assert (site / name).is_file(), name
    assert "http" not in (site / "index.html").read_text(), "the site loads nothing from outside"
    index = index_data(site)
    assert [r["key"] for r in index["rows"]] == ds.keys and index["has_eval"] and index["has_grasp"]
    assert {r["split"] for r in index["rows"]} == set(ds.manifest["splits"])
    report = json.loads(inputs.report.read_text())
    trials = json.loads(inputs.grasp.read_text())["trials"]
    sample = ds.get(trials[0]["key"])
    page = page_data(site, sample.key)
    assert [i["id"] for i in page["instances"]] == sample.instance_ids.tolist()
    assert page["provenance"][0] == ["scene seed", str(sample.meta["scene_seed"])]
    assert page["trials"][0]["outcome"] == trials[0]["outcome"]
    ious = {(r["key"], r["instance_id"]): r["iou_full"] for r in report["per_instance"]}
    assert [i["iou_full"] for i in page["instances"]] == [round(ious[(sample.key, int(i))], 2)
                                                          for i in sample.instance_ids]
    predicted = manifests.load(inputs.predictions).get(sample.key)
    assert [i["predicted"] for i in page["instances"]] == mask_runs(predicted.amodal_masks)
    first_object = sample.meta["scene"]["objects"][sample.meta["instance_objects"][0]]
    assert page["instances"][0]["colour"]["rgba"] == [round(c, 3) for c in first_object["color"]]


def test_mask_runs_paint_back_the_mask():
    masks = random_sample(3).amodal_masks
    for mask, runs in zip(masks, mask_runs(masks)):
        x, y, w, h = runs[:4]
        flat, pos = [], False
        for length in runs[4:]:
            flat += [pos] * length
            pos = not pos
        painted = mask.copy() * False
        painted[y:y + h, x:x + w] = [flat[r * w:(r + 1) * w] for r in range(h)]
        assert (painted == mask).all()


def test_an_image_without_instances_gets_its_plain_thumbnail():
    """A generated view may see no object at all (an oblique view past the table)."""
    sample = random_sample(2)
    empty = manifests.Sample(rgb=sample.rgb, depth=sample.depth, K=sample.K,
                             visible_masks=sample.visible_masks[:0], amodal_masks=sample.amodal_masks[:0],
                             instance_ids=sample.instance_ids[:0], categories=[])
    picture = thumbnail(empty)
    assert picture.dtype == "uint8" and picture.shape[2] == 3 and picture.std() > 0


def test_rebuild_redraws_only_what_changed_and_removes_what_left(inputs, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(inputs.dataset, data)
    site = tmp_path / "site"
    first = build_site(SiteConfig(data, site, chunk_size=2, show_progress=False))
    assert first.drawn == first.chunks == 3
    stamps = {p: p.stat().st_mtime_ns for p in site.rglob("*") if p.is_file()}
    again = build_site(SiteConfig(data, site, chunk_size=2, show_progress=False))
    assert again.drawn == 0
    assert {p: p.stat().st_mtime_ns for p in site.rglob("*") if p.is_file()} == stamps
    (site / "img" / f"{manifests.load(data).keys[-1]}-rgb.jpg").unlink()
    assert build_site(SiteConfig(data, site, chunk_size=2, show_progress=False)).drawn == 1
    manifest = json.loads((data / "manifest.json").read_text())
    gone = manifest["shards"].pop(0)
    manifest["splits"] = {k: [key for key in v if key not in gone["keys"]] for k, v in manifest["splits"].items()}
    (data / "manifest.json").write_text(json.dumps(manifest))
    shrunk = build_site(SiteConfig(data, site, chunk_size=2, show_progress=False))
    assert shrunk.images == 4 and shrunk.drawn == 2
    assert not any((site / "pages" / f"{key}.html").exists() for key in gone["keys"])
    assert not (site / "build" / "chunk-00002.json").exists()


def test_two_workers_draw_the_same_bytes_as_one(inputs, tmp_path):
    sites = []
    for workers in (1, 2):
        site = tmp_path / f"w{workers}"
        build_site(SiteConfig(inputs.dataset, site, eval_report=inputs.report, grasp_report=inputs.grasp,
                              workers=workers, chunk_size=2, show_progress=False))
        sites.append(tree(site))
    assert sites[0] == sites[1]


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("amodal: error: "), err
    return err[0]


def test_missing_shard(inputs, tmp_path, capsys):
    data = tmp_path / "data"
    shutil.copytree(inputs.dataset, data)
    shard = data / json.loads((data / "manifest.json").read_text())["shards"][1]["path"]
    shard.unlink()
    assert main(["browse", str(data), "--out", str(tmp_path / "site")]) == 2
    assert one_error_line(capsys) == f"amodal: error: {shard}: missing shard (listed in {data / 'manifest.json'})"


def test_eval_report_of_another_dataset(inputs, tmp_path, capsys):
    other = tmp_path / "other.json"
    report = json.loads(inputs.report.read_text())
    report["settings"]["manifest_sha256"] = "0" * 64
    other.write_text(json.dumps(report))
    assert main(["browse", str(inputs.dataset), "--out", str(tmp_path / "site"), "--eval", str(other)]) == 2
    line = one_error_line(capsys)
    assert line.startswith(f"amodal: error: {other}: evaluates another dataset")


def test_grasp_report_of_other_images(inputs, tmp_path, capsys):
    other = tmp_path / "replay.json"
    report = json.loads(inputs.grasp.read_text())
    report["trials"][0]["key"] = "elsewhere_7"
    other.write_text(json.dumps(report))
    assert main(["browse", str(inputs.dataset), "--out", str(tmp_path / "site"), "--grasp", str(other)]) == 2
    assert one_error_line(capsys).startswith(f"amodal: error: {other}: trial image 'elsewhere_7' is not in")


@pytest.mark.parametrize("fault, message", [
    ("folder", "not empty and not a site made by 'amodal browse'"),
    ("report", "has no per_instance results"),
    ("json", "not valid JSON"),
    ("predictions", "no such manifest"),
])
def test_other_bad_input(inputs, tmp_path, capsys, fault, message):
    site, report = tmp_path / "site", tmp_path / "report.json"
    args = ["browse", str(inputs.dataset), "--out", str(site)]
    if fault == "folder":
        site.mkdir()
        (site / "notes.txt").write_text("mine")
    elif fault == "report":
        report.write_text(json.dumps({k: v for k, v in json.loads(inputs.report.read_text()).items()
                                      if k != "per_instance"}))
        args += ["--eval", str(report)]
    elif fault == "json":
        report.write_text("{")
        args += ["--grasp", str(report)]
    else:
        args += ["--eval", str(inputs.report), "--predictions", str(tmp_path / "nowhere")]
    assert main(args) == 2
    assert message in one_error_line(capsys)
