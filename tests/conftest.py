import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "mission_files" / "scenarios"
sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/layouts.py


@pytest.fixture
def scenarios_dir() -> Path:
    return SCENARIOS
