"""Every benchmark script explains its options: ``--help`` prints them and exits 0 (a script
whose argument parser is broken fails here, not on the day its figures are wanted)."""
import importlib
import sys
from pathlib import Path

import pytest

SCRIPTS = (Path(__file__).parents[1] / "benchmarks").glob("*.py")
BENCHMARKS = sorted(p.stem for p in SCRIPTS if 'if __name__ == "__main__":' in p.read_text())  # not the helpers


@pytest.mark.parametrize("name", BENCHMARKS)
def test_a_benchmark_prints_its_help(name, monkeypatch, capsys):
    module = importlib.import_module(f"benchmarks.{name}")
    monkeypatch.setattr(sys, "argv", [f"benchmarks.{name}", "--help"])
    with pytest.raises(SystemExit) as exited:
        module.main()
    assert exited.value.code == 0 and "usage:" in capsys.readouterr().out
