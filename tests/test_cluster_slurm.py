"""Cluster runs: ``--shard slurm`` reads a job array's task and count, and the sbatch scripts of
docs/cluster.md, run task by task here with the Slurm variables set, then merged, give the same
bytes as one machine's run."""
import argparse
import os
import subprocess
import sys
from pathlib import Path

import pytest
from convert_fixtures import write_uoais_sim
from datagen_fixtures import cache_dir  # noqa: F401

from amodal.cli import main
from amodal.commands.options import job_slice, slurm_slice

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "docs" / "cluster"
GENERATE = ["--scenes", "3", "--views", "1", "--width", "64", "--height", "48", "--objects-per-scene", "2:3",
            "--shard-scenes", "1"]


def array_env(task: int, count: int) -> dict[str, str]:
    """The environment of task ``task`` of a ``--array=0-{count-1}`` job, ``amodal`` on the PATH."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}
    env.update(SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_COUNT=str(count), SLURM_ARRAY_TASK_MIN="0",
               SLURM_ARRAY_TASK_MAX=str(count - 1), SLURM_CPUS_PER_TASK="1",
               PATH=os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")]))
    return env


def sbatch_task(script: str, env: dict[str, str], *args: object) -> None:
    """Run one task of ``docs/cluster/<script>`` as Slurm would: bash, in the job's environment."""
    done = subprocess.run(["bash", str(SCRIPTS / script), *map(str, args)], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def dataset_bytes(out: Path) -> dict[str, bytes]:
    """manifest.json and every shard file of a dataset, byte for byte."""
    files = [out / "manifest.json", *sorted((out / "shards").glob("*.h5"))]
    return {str(f.relative_to(out)): f.read_bytes() for f in files}


def test_shard_slurm_reads_the_array_task():
    assert slurm_slice({"SLURM_ARRAY_TASK_ID": "2", "SLURM_ARRAY_TASK_COUNT": "4"}) == (2, 4)
    assert slurm_slice(array_env(5, 16)) == (5, 16)
    with pytest.raises(argparse.ArgumentTypeError, match="SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT not set"):
        slurm_slice({})
    with pytest.raises(argparse.ArgumentTypeError, match=r"numbered 1-16, not 0-15; submit it as --array=0-15"):
        slurm_slice({**array_env(3, 16), "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_MAX": "16"})
    with pytest.raises(argparse.ArgumentTypeError, match=r"numbered 3-3, not 0-0"):
        slurm_slice({**array_env(3, 1), "SLURM_ARRAY_TASK_MIN": "3", "SLURM_ARRAY_TASK_MAX": "3"})
    assert job_slice("1/3") == (1, 3)


def test_shard_slurm_outside_a_job_array_is_a_clear_error(tmp_path, monkeypatch, capsys):
    for name in [k for k in os.environ if k.startswith("SLURM_")]:
        monkeypatch.delenv(name)
    with pytest.raises(SystemExit) as exit_:
        main(["generate", "--out", str(tmp_path / "x"), "--shard", "slurm"])
    assert exit_.value.code == 2
    assert "--shard: slurm: SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT not set" in capsys.readouterr().err


def test_the_doc_shows_the_scripts_as_they_are():
    doc = (ROOT / "docs" / "cluster.md").read_text()
    for script in sorted(SCRIPTS.glob("*.sbatch")):
        assert f"```bash\n{script.read_text()}```" in doc, script.name
        assert subprocess.run(["bash", "-n", str(script)]).returncode == 0


def test_generate_array_then_merge_is_one_machines_dataset(tmp_path, cache_dir):  # noqa: F811
    options = [*GENERATE, "--cache", cache_dir]
    one, array = tmp_path / "one" / "foam", tmp_path / "array" / "foam"
    assert main(["generate", "--out", str(one), *map(str, options)]) == 0
    for task in range(3):
        sbatch_task("generate.sbatch", array_env(task, 3), array, *options)
    sbatch_task("merge.sbatch", array_env(0, 1), array)
    assert dataset_bytes(array) == dataset_bytes(one)


def test_convert_array_then_merge_is_one_machines_dataset(tmp_path):
    src = tmp_path / "UOAIS-Sim"
    write_uoais_sim(src, {"train": 5, "val": 2})
    options = ["--shard-size", "2"]
    one, array = tmp_path / "one" / "uoais", tmp_path / "array" / "uoais"
    assert main(["convert", "uoais-sim", str(src), "--out", str(one), *options]) == 0
    for task in range(2):
        sbatch_task("convert.sbatch", array_env(task, 2), array, "uoais-sim", src, *options)
    redo = {**array_env(1, 1), "SHARD": "1/2", "SLURM_ARRAY_TASK_ID": "1", "SLURM_ARRAY_TASK_MIN": "1",
            "SLURM_ARRAY_TASK_MAX": "1"}
    sbatch_task("convert.sbatch", redo, array, "uoais-sim", src, *options)  # task 1 again: resumes, all done
    sbatch_task("merge.sbatch", array_env(0, 1), array)
    assert dataset_bytes(array) == dataset_bytes(one)
