"""manifest.schema.json: what the writers write conforms, constructed faults are named by JSON path,
our checker and the standard (``jsonschema``, when installed) agree, and the checker implements
every keyword the schema uses."""
import json

import numpy as np
import pytest
from manifests_fixtures import random_sample, run_job

import manifests
from amodal.cli import main
from datagen.toy_scenes import write_synthetic
from manifests.merge import merge
from manifests.schema import RULES, UnsupportedSchema, check_manifest, json_path, load_schema, unsupported_keywords
from manifests.validate import validate

try:
    import jsonschema
except ImportError:
    jsonschema = None


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """Three toy scenes (train and val) in two shards."""
    out = tmp_path_factory.mktemp("schema") / "toy"
    write_synthetic(out, images=2, val_images=1, height=16, width=20, shard_size=2)
    return out


@pytest.fixture()
def good(synthetic):
    """A fresh copy of the toy dataset's manifest dict, for a test to break."""
    return json.loads((synthetic / "manifest.json").read_text())


def standard_paths(manifest) -> list[str] | None:
    """JSON paths of jsonschema's Draft 2020-12 errors on ``manifest``; None without jsonschema."""
    if jsonschema is None:
        return None
    validator = jsonschema.Draft202012Validator(load_schema())
    return [json_path(tuple(error.absolute_path)) for error in validator.iter_errors(manifest)]


def within(path: str, where: str) -> bool:
    """``path`` is ``where`` or lies below it (jsonschema names the object for a missing or
    unexpected property, ours the property)."""
    return where == "$" or path == where or path.startswith((where + ".", where + "["))


def small_datasets(root) -> list:
    """Datasets written by a Writer with rules, an empty Writer, and a merge of datasets with
    different producers."""
    rng = np.random.default_rng(0)
    with manifests.Writer(root / "a", name="a", producer={"tool": "t", "version": "1", "seed": None,
                                                          "rules": {"max_visible_outside_amodal": 0.5}}) as w:
        w.add(random_sample(rng, n=2, h=12, w=16, key="a0"), split="test")
    with manifests.Writer(root / "b", name="b", producer={"tool": "other"}) as w:
        w.add(random_sample(rng, n=1, h=12, w=16, key="b0"))
    with manifests.Writer(root / "empty", name="empty", producer={}):
        pass
    merge([root / "a", root / "b"], root / "merged")
    return [root / name for name in ("a", "empty", "merged")]


def test_what_our_writers_write_conforms(synthetic, tmp_path, monkeypatch):
    monkeypatch.setenv("JOB_BAD", "1")
    run_job(str(tmp_path / "job"), 4, slice_=(0, 2), on_error="skip")
    paths = [synthetic, tmp_path / "job", *small_datasets(tmp_path)]
    for path in paths:
        manifest = json.loads((path / "manifest.json").read_text())
        assert check_manifest(manifest) == [], path
        assert standard_paths(manifest) in ([], None), path
        assert validate(path, show_progress=False) == [], path
    job = json.loads((tmp_path / "job/manifest.json").read_text())
    assert job["slice"] == [0, 2] and job["skipped"][0]["source"] == "1"
    assert "inputs" in json.loads((tmp_path / "merged/manifest.json").read_text())["producer"]


def test_the_schema_is_a_valid_draft_2020_12_schema():
    schema = load_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema" and schema["$id"]
    assert schema["title"]
    if jsonschema is not None:
        jsonschema.Draft202012Validator.check_schema(schema)


def property_schemas(schema, where=""):
    """Every (path, subschema) named in a ``properties`` map anywhere in ``schema``."""
    if isinstance(schema, dict):
        for name, sub in schema.get("properties", {}).items():
            yield f"{where}.{name}", sub
        for key, value in schema.items():
            yield from property_schemas(value, f"{where}.{key}")
    elif isinstance(schema, list):
        for i, value in enumerate(schema):
            yield from property_schemas(value, f"{where}[{i}]")


def test_every_property_has_a_description():
    assert [where for where, sub in property_schemas(load_schema()) if "description" not in sub] == []


def keywords_in(schema) -> set[str]:
    """The keywords ``schema`` uses anywhere (names in ``properties`` and ``$defs`` are none)."""
    if isinstance(schema, list):
        return set().union(*map(keywords_in, schema))
    if not isinstance(schema, dict):
        return set()
    found = set(schema)
    for keyword, value in schema.items():
        found |= keywords_in(list(value.values()) if keyword in ("properties", "$defs") else value)
    return found


def test_the_checker_implements_every_keyword_the_schema_uses_and_no_more():
    assert unsupported_keywords(load_schema()) == []
    assert set(RULES) <= keywords_in(load_schema())


@pytest.mark.parametrize("schema, named", [
    ({"type": "object", "patternProperties": {"^x": {}}}, "patternProperties (unknown keyword)"),
    ({"properties": {"a": {"items": {"anyOf": [{}]}}}}, "properties.a.items.anyOf (unknown keyword)"),
    ({"$ref": "#/$defs/missing"}, "['$ref'] ('#/$defs/missing' resolves to no"),
    ({"$ref": "other.json#/x"}, "['$ref'] ('other.json#/x' resolves to no"),
    ({"type": "float"}, "type (unknown type in 'float')"),
])
def test_an_unsupported_keyword_fails_loudly(schema, named):
    with pytest.raises(UnsupportedSchema, match="does not implement") as caught:
        check_manifest({}, schema)
    assert named in str(caught.value)


def remove(root, *path):
    """Delete ``root[path...]``; returns ``root``."""
    *parents, last = path
    obj = root
    for part in parents:
        obj = obj[part]
    del obj[last]
    return root


def put(root, value, *path):
    """Set ``root[path...] = value``; returns ``root``."""
    *parents, last = path
    obj = root
    for part in parents:
        obj = obj[part]
    obj[last] = value
    return root


FAULTS = [  # (what, edit of the manifest dict, the JSON path our checker must name)
    ("missing top-level field", lambda m: remove(m, "stats"), "stats"),
    ("missing shard field", lambda m: remove(m, "shards", 1, "sha256"), "shards[1].sha256"),
    ("wrong type: name", lambda m: put(m, 7, "name"), "name"),
    ("wrong type: bytes as text", lambda m: put(m, "33083", "shards", 0, "bytes"), "shards[0].bytes"),
    ("boolean is no integer", lambda m: put(m, True, "shards", 0, "num_images"), "shards[0].num_images"),
    ("sha256 not hex", lambda m: put(m, "xyz", "shards", 1, "sha256"), "shards[1].sha256"),
    ("sha256 upper case", lambda m: put(m, "A" * 64, "shards", 1, "sha256"), "shards[1].sha256"),
    ("negative count", lambda m: put(m, -1, "stats", "num_instances"), "stats.num_instances"),
    ("fractional count", lambda m: put(m, 2.5, "shards", 0, "num_instances"), "shards[0].num_instances"),
    ("unknown enum value", lambda m: put(m, 1, "stats", "occlusion_histogram", "10-20"),
     "stats.occlusion_histogram['10-20']"),
    ("missing histogram bucket", lambda m: remove(m, "stats", "occlusion_histogram", "75-100"),
     "stats.occlusion_histogram['75-100']"),
    ("wrong format", lambda m: put(m, "amodal-shard", "format"), "format"),
    ("newer format version", lambda m: put(m, 2, "format_version"), "format_version"),
    ("unknown shard field", lambda m: put(m, "x", "shards", 0, "checksum"), "shards[0].checksum"),
    ("bad image key", lambda m: put(m, "scene 0", "splits", "train", 0), "splits.train[0]"),
    ("repeated key", lambda m: put(m, ["scene0000", "scene0000"], "shards", 0, "keys"), "shards[0].keys[1]"),
    ("short slice", lambda m: put(m, [0], "slice"), "slice"),
    ("slice of no slices", lambda m: put(m, [0, 0], "slice"), "slice[1]"),
    ("rule out of range", lambda m: put(m, {"max_visible_outside_amodal": 1.5}, "producer", "rules"),
     "producer.rules.max_visible_outside_amodal"),
    ("unknown rule", lambda m: put(m, {"max_visible": 0.1}, "producer", "rules"),
     "producer.rules.max_visible"),
    ("fractional seed", lambda m: put(m, 0.5, "producer", "seed"), "producer.seed"),
    ("shard outside the folder", lambda m: put(m, "../shards/shard-00000.h5", "shards", 0, "path"),
     "shards[0].path"),
    ("absolute shard path", lambda m: put(m, "/data/shard-00000.h5", "shards", 0, "path"), "shards[0].path"),
    ("image size name", lambda m: put(m, 1, "stats", "image_sizes", "20by16"), "stats.image_sizes['20by16']"),
    ("skipped lacks reason", lambda m: put(m, [{"source": "a.png"}], "skipped"), "skipped[0].reason"),
    ("extra stat not summable", lambda m: put(m, "many", "stats", "notes"), "stats.notes"),
    ("not an object", lambda m: [], "$"),
]


@pytest.mark.parametrize("edit, where", [f[1:] for f in FAULTS], ids=[f[0] for f in FAULTS])
def test_each_fault_is_named_by_path_and_rejected_by_the_standard(good, edit, where):
    broken = edit(good)
    problems = check_manifest(broken)
    assert len(problems) == 1 and problems[0].startswith(f"{where}: "), problems
    standard = standard_paths(broken)
    if standard is not None:
        assert len(standard) == 1 and within(where, standard[0]), standard


@pytest.mark.parametrize("edit", [
    lambda m: put(m, 1.0, "format_version"),                       # JSON: 1.0 is the integer 1
    lambda m: put(m, {"made": "today"}, "provenance"),             # unknown top-level keys are read past
    lambda m: m["producer"].update(method="x", source="y"),       # producers are free-form
    lambda m: put(m, {"extra": {"a": 1, "b": {"c": 2.5}}}, "stats", "more"),
    lambda m: put(m, [0, 1], "slice"),
], ids=["float-version", "extra-top-level", "producer-fields", "nested-extra-stat", "slice"])
def test_both_accept_alike(good, edit):
    edit(good)
    assert check_manifest(good) == []
    assert standard_paths(good) in ([], None)


def test_validate_reports_schema_faults_alone(synthetic, tmp_path):
    broken = tmp_path / "broken"
    (broken / "shards").mkdir(parents=True)
    manifest = json.loads((synthetic / "manifest.json").read_text())
    manifest["shards"][1]["sha256"] = "xyz"
    (broken / "manifest.json").write_text(json.dumps(manifest))   # no shard file at all
    faults = validate(broken, show_progress=False)
    assert [(f.shard, f.key) for f in faults] == [("manifest.json", None)]
    assert str(faults[0]) == "manifest.json: shards[1].sha256: 'xyz' does not match ^[0-9a-f]{64}$"


def test_cli_validate_prints_the_json_path(synthetic, tmp_path, capsys):
    assert main(["manifest", "validate", str(synthetic)]) == 0
    assert capsys.readouterr().out.strip().endswith(": valid")
    bad = tmp_path / "bad"
    bad.mkdir()
    manifest = json.loads((synthetic / "manifest.json").read_text())
    manifest["stats"]["num_images"] = -3
    (bad / "manifest.json").write_text(json.dumps(manifest))
    assert main(["manifest", "validate", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "FAULT manifest.json: stats.num_images: -3 is less than the minimum of 0" in out
