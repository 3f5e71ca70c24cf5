"""The Python snippets of docs/API.md, docs/ARCHITECTURE.md and of the README's first section run as written, in order,
in an empty folder, and the README shows the real `amodal --help`: documentation that cannot drift from
the code."""
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def snippets(text: str) -> list[str]:
    return FENCE.findall(text)


def run_as_one_script(code: str, folder: Path) -> subprocess.CompletedProcess:
    script = folder / "snippets.py"
    script.write_text(code)
    return subprocess.run([sys.executable, str(script)], cwd=folder, capture_output=True, text=True, timeout=600)


def test_the_api_page_runs(tmp_path):
    blocks = snippets((ROOT / "docs/API.md").read_text())
    assert len(blocks) >= 8
    done = run_as_one_script("\n".join(blocks), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "mIoU full: convex hull" in done.stdout and "{'Good':" in done.stdout


def test_the_architecture_page_runs(tmp_path):
    blocks = snippets((ROOT / "docs/ARCHITECTURE.md").read_text())
    assert len(blocks) >= 5
    done = run_as_one_script("\n".join(blocks), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    out = done.stdout
    assert "1 image converted by the boxes format" in out and "grey renderer: True" in out, out
    assert "grown mIoU full:" in out and "dilate:3 resolves: True" in out, out


def test_the_readme_first_section_runs(tmp_path):
    readme = (ROOT / "README.md").read_text()
    first = readme[:readme.index("\n## ")]
    blocks = snippets(first)
    assert blocks, "the README's first section shows the library in a few lines"
    done = run_as_one_script("\n".join(blocks), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip()


def test_the_readme_shows_the_real_top_level_help():
    readme = (ROOT / "README.md").read_text()
    start = readme.index("$ amodal --help\n") + len("$ amodal --help\n")
    shown = readme[start:readme.index("```", start)]
    done = subprocess.run([sys.executable, "-m", "amodal", "--help"], capture_output=True, text=True,
                          env={**os.environ, "COLUMNS": "80"})
    assert done.returncode == 0 and shown == done.stdout


def test_a_failing_snippet_fails_the_run(tmp_path):
    done = run_as_one_script("\n".join(snippets("```python\nimport manifests\nmanifests.load('missing')\n```\n")),
                             tmp_path)
    assert done.returncode != 0 and "missing" in done.stderr
