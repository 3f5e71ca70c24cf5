"""A command whose output is piped into ``head`` ends quietly: exit 0, nothing on stderr."""
import os
import subprocess
import sys

from eval_fixtures import random_sample, write_manifest

AMODAL = [sys.executable, "-m", "amodal"]


def test_a_reader_that_has_gone_ends_the_command_quietly(tmp_path):
    manifest = write_manifest(tmp_path / "data", {"train": [random_sample(i) for i in range(3)]})
    # the reader's end closed before the command writes: its first print meets a broken pipe
    read, write = os.pipe()
    os.close(read)
    closed = subprocess.run([*AMODAL, "manifest", "info", str(manifest)], stdout=write, stderr=subprocess.PIPE)
    os.close(write)
    assert closed.returncode == 0 and closed.stderr == b""
    piped = subprocess.run(["bash", "-c", f"set -o pipefail; {' '.join(AMODAL)} manifest info {manifest} | head -1"],
                           capture_output=True)
    assert piped.returncode == 0 and piped.stderr == b""
    assert piped.stdout.decode().startswith("evaltest  (")
