"""A folder with the paper recording and its run beside it, processed once."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from evlog.config import load_config
from evlog.pipeline import process_recording


@pytest.fixture(scope="session")
def run_dir(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``paper.mcap`` and ``paper.run.mcap`` side by side."""
    folder = tmp_path_factory.mktemp("check")
    shutil.copy(recordings["mcap"], folder / "paper.mcap")
    process_recording(folder / "paper.mcap", folder / "paper.run.mcap", load_config())
    return folder
