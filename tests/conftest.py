import os
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

#: the EPA schedules mirror tests and CI read (never committed to the project)
CYCLES_MIRROR = Path(os.environ.get("CYCLES_MIRROR") or ROOT.parent / "shared" / "data" / "cycles")
if not CYCLES_MIRROR.is_absolute():
    CYCLES_MIRROR = (ROOT / CYCLES_MIRROR).resolve()


@pytest.fixture
def tiny_kit(tmp_path):
    """A valid tiny kit under ``tmp_path/raw``; returns the project root ``tmp_path``."""
    from kitfixture import write_kit

    return write_kit(tmp_path)


@pytest.fixture(scope="session")
def cycles_mirror():
    if not (CYCLES_MIRROR / "udds.csv").is_file():
        pytest.skip(f"no EPA schedule mirror at {CYCLES_MIRROR}")
    return CYCLES_MIRROR
