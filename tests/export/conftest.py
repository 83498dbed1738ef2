"""The paper sample processed once, with a tracked cell and its CSV beside it."""

from __future__ import annotations

from pathlib import Path

import pytest

from evlog.config import load_config
from evlog.pipeline import process_recording

TRACKED = (36, 28)


@pytest.fixture(scope="session")
def paper_run(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``paper.run.mcap`` tracking cell (36, 28); its ``timeline.csv`` in ``csv/``."""
    out = tmp_path_factory.mktemp("export_run")
    config = load_config(overrides=[f"timeline.cells=[[{TRACKED[0]}, {TRACKED[1]}]]"])
    process_recording(recordings["mcap"], out / "paper.run.mcap", config, csv_dir=out / "csv")
    return out / "paper.run.mcap"
