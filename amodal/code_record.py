"""The code a result ran on: the git commit and state of the checkout that holds the packages,
a digest of their sources, and the versions of Python, numpy and torch.

Record (a JSON-ready dict, the ``code`` of a demo's ``demo.json`` and of the evaluation, grasp and
real-frame reports' ``settings``):

- ``commit``: the hex of git's ``HEAD`` when the packages are run from a git checkout (the work
  tree whose top folder holds the imported ``amodal``); ``null`` otherwise (an installed wheel,
  no git);
- ``dirty``: whether ``git status`` lists a change to a tracked file or an untracked file git
  does not ignore anywhere in that checkout; ``null`` with ``commit``;
- ``source_digest``: ``"sha256:<64 hex>"`` over the source files of the packages
  :data:`PACKAGES` (:func:`source_files`), so the same sources give the same digest, in a
  checkout or a wheel install: the sha256 of, for each file by its relative path (``/``
  separated), the path, a NUL byte and the hex sha256 of the file's bytes;
- ``torch``, ``numpy``: the installed distributions' versions (``torch`` ``null`` when not
  installed); ``python``: the interpreter's version (``"3.11.9"``).

Cheap enough for every report (three git calls and one read of the sources) and without torch:
versions are read from the installed distributions' metadata, not by importing them.
"""
from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from collections.abc import Iterator
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from manifests.shard import sha256_file

PACKAGES = ("amodal", "converters", "datagen", "lacnet", "manifests")
# the data files each package ships beside its modules, as pyproject.toml's [tool.setuptools.package-data]
PACKAGE_DATA = {"amodal.browse": ("static/*.css", "static/*.js"), "manifests": ("manifest.schema.json",)}
GIT_TIMEOUT_S = 10.0


def code_record(root: Path | None = None) -> dict:
    """The record of the code (module docstring) of the packages under ``root`` (default: the
    folder that holds the imported ``amodal``), for a result to say what it ran on."""
    root = package_root() if root is None else Path(root)
    commit, dirty = git_state(root)
    return {"commit": commit, "dirty": dirty, "source_digest": source_digest(root),
            "torch": installed_version("torch"), "numpy": installed_version("numpy"),
            "python": platform.python_version()}


def package_root() -> Path:
    """The folder that holds the imported ``amodal`` package and the other packages beside it
    (a checkout's top folder, or site-packages)."""
    return Path(__file__).resolve().parents[1]


def git_state(root: Path) -> tuple[str | None, bool | None]:
    """(HEAD's hex, whether the work tree has changes) of the git checkout whose top folder is
    ``root``; (None, None) when ``root`` is no such top folder or git is missing or fails."""
    top = _git(root, "rev-parse", "--show-toplevel")
    if top is None or Path(top.strip()).resolve() != Path(root).resolve():
        return None, None
    commit = _git(root, "rev-parse", "--verify", "HEAD")
    status = _git(root, "--no-optional-locks", "status", "--porcelain", "--untracked-files=normal")
    if commit is None or status is None:
        return None, None
    return commit.strip(), bool(status.strip())


def _git(root: Path, *args: str) -> str | None:
    """git's output of ``args`` run on the work tree at ``root``; None when it fails or is missing.
    The environment's ``GIT_*`` variables (a git hook's ``GIT_DIR``) are left out: they would name
    another repository."""
    env = {key: value for key, value in os.environ.items() if not key.startswith("GIT_")}
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, env=env,
                              timeout=GIT_TIMEOUT_S, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout if done.returncode == 0 else None


def source_files(root: Path) -> list[str]:
    """The relative paths (``/`` separated, sorted) of the source files of :data:`PACKAGES` under
    ``root``, as a wheel holds them: every ``.py`` file of every package folder (a folder with an
    ``__init__.py``, reached through package folders; no ``__pycache__``) and the package data
    files of :data:`PACKAGE_DATA`. A package missing under ``root`` has none."""
    root = Path(root)
    files = set()
    for name in PACKAGES:
        for package in _package_folders(root / name):
            files.update(p for p in package.glob("*.py") if p.is_file())
            dotted = package.relative_to(root).as_posix().replace("/", ".")
            for pattern in PACKAGE_DATA.get(dotted, ()):
                files.update(p for p in package.glob(pattern) if p.is_file())
    return sorted(p.relative_to(root).as_posix() for p in files)


def _package_folders(folder: Path) -> Iterator[Path]:
    """``folder`` and the folders below it that are Python packages, as setuptools finds them:
    a folder holding ``__init__.py`` whose name has no dot, looked into only when it is one."""
    if "." in folder.name or not (folder / "__init__.py").is_file():
        return
    yield folder
    for child in sorted(folder.iterdir()):
        if child.is_dir():
            yield from _package_folders(child)


def source_digest(root: Path) -> str:
    """``"sha256:<hex>"`` of the source files under ``root`` (:func:`source_files`, module docstring)."""
    return "sha256:" + files_digest(Path(root), source_files(root))


def files_digest(root: Path, relative: list[str]) -> str:
    """Hex sha256 over the files ``relative`` (paths under ``root``, in the order given): for each,
    its path, a NUL byte and the hex sha256 of its bytes."""
    digest = hashlib.sha256()
    for path in relative:
        digest.update(path.encode() + b"\0" + sha256_file(Path(root) / path).encode())
    return digest.hexdigest()


def installed_version(distribution: str) -> str | None:
    """The installed ``distribution``'s version from its metadata (no import); None when absent."""
    try:
        return version(distribution)
    except PackageNotFoundError:
        return None
