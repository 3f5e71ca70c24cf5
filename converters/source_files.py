"""What every converter does with a source tree's names and JSON files: image keys made safe,
natural (numeric) name order, and JSON read strictly with one-line InputErrors."""
from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from manifests.errors import InputError


def key_part(text: str) -> str:
    """``text`` made safe for an image key (characters outside ``[A-Za-z0-9_.-]`` become ``-``)."""
    return re.sub(r"[^A-Za-z0-9_.\-]", "-", text)


def read_json(path: Path) -> Any:
    """Parsed JSON of ``path``; InputError naming the file when missing, truncated or malformed."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: missing file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        ends_early = exc.pos >= len(text.rstrip()) or exc.msg.startswith("Unterminated string")
        what = "truncated JSON" if ends_early else "malformed JSON"
        raise InputError(f"{path}: {what} ({exc.msg} at line {exc.lineno} column {exc.colno})") from None


def natural_key(text: str) -> list:
    """Sort key that orders embedded numbers numerically (``learn2`` before ``learn10``)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]
