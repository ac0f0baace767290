from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "mission_files" / "scenarios"


@pytest.fixture
def scenarios_dir() -> Path:
    return SCENARIOS
