"""The unified amodal RGB-D format and the machinery every dataset job shares: samples, HDF5
shards, manifests, readers and writers, validation and merging, sharded resumable jobs
(``manifests.jobs``, ``manifests.worker_pool``), atomic writes, progress display, drawing, and
the input errors every command reports; ``manifests.summary(path)`` is a dataset's counts at a glance.

    import manifests
    ds = manifests.load("out/manifest.json", split="train")
    s = ds[0]                              # a manifests.Sample
    with manifests.Writer("out", name="mine", producer={...}) as w:
        w.add(s, split="train")

The on-disk layout is specified in docs/FORMAT.md and the module docstrings of
``manifests.shard`` and ``manifests.manifest``.
"""
from manifests.dataset import Dataset, load, opened
from manifests.errors import InputError
from manifests.manifest import ShardRecord, read_manifest, summary
from manifests.sample import Sample
from manifests.writer import Writer, finish, finished_record, write_shard

__all__ = ["Dataset", "InputError", "Sample", "ShardRecord", "Writer", "finish", "finished_record",
           "load", "opened", "read_manifest", "summary", "write_shard"]
