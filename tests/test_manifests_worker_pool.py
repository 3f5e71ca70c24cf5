"""Worker replacement: every call still runs once, in a process that has served at most the limit,
and a job whose workers are replaced after every shard writes what one worker writes."""
import json
import os

import pytest
from manifests_fixtures import produce

from manifests import jobs
from manifests.worker_pool import run_unordered


def test_each_worker_serves_at_most_its_limit():
    calls = [(k,) for k in range(7)]
    results = dict(run_unordered(_pid_and_value, calls, workers=2, calls_per_worker=2))
    assert sorted(results) == list(range(7))
    assert [value for _, value in (results[k] for k in range(7))] == [k * k for k in range(7)]
    per_pid: dict[int, int] = {}
    for pid, _ in results.values():
        per_pid[pid] = per_pid.get(pid, 0) + 1
    assert os.getpid() not in per_pid
    assert max(per_pid.values()) <= 2 and len(per_pid) >= 4


def test_a_failing_call_is_raised():
    with pytest.raises(ValueError, match="call 3"):
        list(run_unordered(_fail_at_three, [(k,) for k in range(6)], workers=2, calls_per_worker=1))


def test_a_config_error_in_a_worker_reaches_the_parent_whole():
    from manifests.errors import ConfigError
    with pytest.raises(ConfigError, match=r"^batch_size=4: need 1..3") as raised:
        list(run_unordered(_bad_config, [(4,)], workers=1, calls_per_worker=1))
    assert raised.value.field == "batch_size"


def _bad_config(size):
    from manifests.errors import ConfigError
    raise ConfigError("batch_size", size, "need 1..3")


def _tree(out):
    shards = {p.name: p.read_bytes() for p in sorted((out / "shards").glob("*.h5"))}
    return {"manifest": json.loads((out / "manifest.json").read_text()), "shards": shards}


def test_replacing_workers_after_every_shard_changes_no_byte(tmp_path):
    def job(out, worker_shards=jobs.WORKER_SHARDS):
        return jobs.Job(out_dir=tmp_path / out, name="testjob", producer={"tool": "tests", "seed": 0},
                        tasks=list(range(10)), produce=produce, shard_size=3, worker_shards=worker_shards)
    jobs.run(job("one"), workers=1, show_progress=False)
    jobs.run(job("replaced", worker_shards=1), workers=2, show_progress=False)
    assert _tree(tmp_path / "replaced") == _tree(tmp_path / "one")


def _pid_and_value(k: int) -> tuple[int, int]:
    return os.getpid(), k * k


def _fail_at_three(k: int) -> int:
    if k == 3:
        raise ValueError(f"call {k}")
    return k


ORPHAN_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from manifests.worker_pool import run_unordered
from test_manifests_worker_pool import _connect_then_sleep
list(run_unordered(_connect_then_sleep, [({address!r},)], workers=1, calls_per_worker=1))
"""


def test_a_worker_whose_parent_is_killed_exits():
    """The worker connects to a socket of ours and stays connected until it exits: its pid arrives
    on the connection, and the connection's end is the worker's end."""
    import signal
    import socket
    import subprocess
    import sys
    from pathlib import Path
    address = f"\0amodal-orphan-test-{os.getpid()}"
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as server:
        server.bind(address)
        server.listen(1)
        server.settimeout(60)
        script = ORPHAN_SCRIPT.format(tests=str(Path(__file__).parent), address=address)
        parent = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE)
        try:
            connection, _ = server.accept()
        except TimeoutError:
            parent.kill()
            pytest.fail(f"no worker connected within 60 s; its parent: exit {parent.wait()}, stderr "
                        f"{parent.stderr.read().decode()[-500:]!r}")
        with connection:
            connection.settimeout(60)
            worker = int(connection.recv(32).decode())
            parent.send_signal(signal.SIGKILL)
            parent.wait()
            connection.settimeout(10)
            try:
                assert connection.recv(1) == b"", "the worker sent more than its pid"
            except TimeoutError:
                os.kill(worker, signal.SIGKILL)
                pytest.fail("the worker outlived its killed parent by 10 s")


def _connect_then_sleep(address: str) -> None:
    import socket
    import time
    client = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    client.connect(address)
    client.sendall(str(os.getpid()).encode())
    time.sleep(60)


def test_a_child_call_runs_beside_the_caller_and_returns_its_value_and_may_start_processes():
    from manifests.worker_pool import ChildCall
    with ChildCall(_pid_and_value, 5) as call:
        pid, value = call.result()
    assert (value, pid != os.getpid()) == (25, True)
    assert ChildCall(run_unordered_squares, 3).result() == [0, 1, 4], "a data loader's workers can start"


def run_unordered_squares(n: int) -> list[int]:
    return sorted(value for _, (_, value) in run_unordered(_pid_and_value, [(k,) for k in range(n)], workers=1,
                                                           calls_per_worker=5))


def test_a_child_calls_exception_is_raised_whole_with_the_childs_traceback():
    from manifests.errors import ConfigError
    from manifests.worker_pool import ChildCall
    with pytest.raises(ConfigError, match=r"^batch_size=4: need 1..3") as raised:
        ChildCall(_bad_config, 4).result()
    assert raised.value.field == "batch_size"
    assert any("_bad_config" in note for note in raised.value.__notes__)


def test_a_child_that_dies_without_an_answer_is_an_error_and_stop_ends_a_running_one():
    import time

    from manifests.worker_pool import ChildCall
    with pytest.raises(RuntimeError, match="died before its call returned .exit code 3"):
        ChildCall(os._exit, 3).result()
    call = ChildCall(time.sleep, 60)
    started = time.monotonic()
    call.stop()
    assert time.monotonic() - started < 30 and not call._process.is_alive()


def test_call_in_child_runs_in_another_process_and_raises_its_exception_here():
    from manifests.errors import ConfigError
    from manifests.worker_pool import call_in_child
    pid, value = call_in_child(_pid_and_value, 6, initializer=os.getpid)
    assert (value, pid != os.getpid()) == (36, True)
    with pytest.raises(ConfigError, match=r"^batch_size=4: need 1..3"):
        call_in_child(_bad_config, 4)
