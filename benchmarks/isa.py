"""Run a measurement in child processes, once with oneDNN free to use every instruction set this CPU
has and once limited to AVX2 (``ONEDNN_MAX_CPU_ISA=AVX2``: the kernels an AVX2-only CPU, one
without AVX-512, bf16 or AMX, runs), and collect what each child prints as JSON.

oneDNN reads the limit once, when torch first runs a kernel, so each setting needs a process of
its own. On an AVX2-only CPU both settings run the same kernels and the two figures agree.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections.abc import Callable

import torch

LIMITS = {"all": None, "AVX2": "AVX2"}
WARM_UP = 2  # untimed steps before a timed row: oneDNN makes its kernels for each new shape on first use


def run_children(module: str, args: list[str]) -> dict[str, dict]:
    """``{limit name: the JSON that python -m module --child ARGS printed on its last line}``
    (``ARGS``: this run's own command-line arguments, as a rule)."""
    results = {}
    for name, isa in LIMITS.items():
        env = {k: v for k, v in os.environ.items() if k != "ONEDNN_MAX_CPU_ISA"}
        if isa is not None:
            env["ONEDNN_MAX_CPU_ISA"] = isa
        done = subprocess.run([sys.executable, "-m", module, "--child", *args], env=env, check=True,
                              stdout=subprocess.PIPE, text=True)
        results[name] = json.loads(done.stdout.strip().splitlines()[-1])
    return results


def table_head(title: str, limits: dict[str, dict]) -> str:
    """The two header lines of a markdown table with one column per limit (its ISA as torch saw it)."""
    return ("| " + title + " | " + " | ".join(f"oneDNN {name} ({r['isa']})" for name, r in limits.items()) + " |\n"
            + "|---|" + "---|" * len(limits))


def measured(module: str, args: argparse.Namespace, child: Callable[[argparse.Namespace], None],
             scenes: str) -> dict[str, dict] | None:
    """In a child (``args.child``): run ``child(args)``, None. Else print the host's line (torch,
    threads, the ``scenes`` measured on, the load) and return :func:`run_children`'s results."""
    if args.child:
        child(args)
        return None
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, {scenes}, load average "
          f"{os.getloadavg()[0]:.1f} (other jobs on the machine slow every figure)")
    return run_children(module, sys.argv[1:])
