"""Atomic writes: the file appears whole under its name or not at all, and an output folder that
is not a folder (a file, a link to nothing) is a clear input error."""
import json

import pytest

from manifests import atomic
from manifests.errors import InputError


def test_a_write_that_raises_leaves_neither_the_file_nor_a_temporary(tmp_path):
    target = tmp_path / "out" / "report.json"
    atomic.write_json(target, {"a": 1})
    with pytest.raises(RuntimeError):
        with atomic.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert json.loads(target.read_text()) == {"a": 1}
    assert [p.name for p in target.parent.iterdir()] == ["report.json"]


@pytest.mark.parametrize("make", ["file", "dangling link"])
def test_an_output_folder_that_is_not_a_folder_is_named(tmp_path, make):
    parent = tmp_path / "train"
    if make == "file":
        parent.write_text("")
    else:
        parent.symlink_to(tmp_path / "gone")
    with pytest.raises(InputError, match=r"train/job\.json: cannot write there, .*train or a folder above it is "
                                         r"not a folder \(a file, or a link to nothing\)"):
        atomic.write_json(parent / "job.json", {})
