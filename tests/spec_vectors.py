"""Where the spec's independent test vectors live: ``../shared/spec/vectors`` beside
the checkout (override with ``EVLOG_SPEC_VECTORS``)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

__all__ = ["load_vector"]

VECTORS = Path(
    os.environ.get(
        "EVLOG_SPEC_VECTORS",
        Path(__file__).resolve().parents[1].parent / "shared" / "spec" / "vectors",
    )
)


def load_vector(name: str) -> Any:
    """The parsed JSON of ``<VECTORS>/<name>.json``; a missing file fails the test."""
    path = VECTORS / f"{name}.json"
    if not path.is_file():
        pytest.fail(f"spec vector {path} not found: set EVLOG_SPEC_VECTORS to its folder")
    return json.loads(path.read_text())
