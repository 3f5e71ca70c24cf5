"""Run a measurement in child processes, once with oneDNN free to use every instruction set this CPU
has and once limited to AVX2 (``ONEDNN_MAX_CPU_ISA=AVX2``: the kernels an AVX2-only CPU, one
without AVX-512, bf16 or AMX, runs), and collect what each child prints as JSON.

oneDNN reads the limit once, when torch first runs a kernel, so each setting needs a process of
its own. On an AVX2-only CPU both settings run the same kernels and the two figures agree.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

LIMITS = {"all": None, "AVX2": "AVX2"}


def run_children(module: str, args: list[str]) -> dict[str, dict]:
    """``{limit name: the JSON that python -m module --child ARGS printed on its last line}``."""
    results = {}
    for name, isa in LIMITS.items():
        env = {k: v for k, v in os.environ.items() if k != "ONEDNN_MAX_CPU_ISA"}
        if isa is not None:
            env["ONEDNN_MAX_CPU_ISA"] = isa
        done = subprocess.run([sys.executable, "-m", module, "--child", *args], env=env, check=True,
                              stdout=subprocess.PIPE, text=True)
        results[name] = json.loads(done.stdout.strip().splitlines()[-1])
    return results
