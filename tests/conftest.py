import os
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from datapaths import CYCLES_MIRROR, require_cycles_mirror  # noqa: E402


@pytest.fixture
def tiny_kit(tmp_path):
    """A valid tiny kit under ``tmp_path/raw``; returns the project root ``tmp_path``."""
    from kitfixture import write_kit

    return write_kit(tmp_path)


@pytest.fixture(scope="session")
def cycles_mirror():
    """The EPA schedule mirror; a test that needs it fails (never skips) without it."""
    return require_cycles_mirror()


@pytest.fixture(scope="session")
def malibu_report(tmp_path_factory, cycles_mirror):
    """reports/malibu.html built by the real workflow in a copy of the project (its tables and traces
    beside it in ``reports/malibu/``); shared by tests/test_report_malibu.py and test_report_traces.py."""
    import subprocess

    work = tmp_path_factory.mktemp("malibu_project")
    for item in ("Snakefile", "workflow", "config", "profiles", "pipeline", "simulate", "reporting", "studies"):
        src = ROOT / item
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, work / item)
    for lab in ("fev", "epa"):
        shutil.copytree(ROOT / "raw" / lab / "malibu", work / "raw" / lab / "malibu")
    exe = Path(sys.executable).with_name("snakemake")
    r = subprocess.run([str(exe), "--cores", "2", "reports/malibu.html", "--config", f"cycles_mirror={cycles_mirror}"],
                       cwd=work, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-4000:]
    return work / "reports" / "malibu.html"


@pytest.fixture(scope="session")
def example_study_page(malibu_report, cycles_mirror):
    """reports/studies/example/summary.html built by the real workflow in the same copy of the project
    (its derived inputs already there), with its traced runs in ``traces/`` beside it."""
    import subprocess

    work = malibu_report.parent.parent
    exe = Path(sys.executable).with_name("snakemake")
    r = subprocess.run([str(exe), "--cores", "2", "reports/studies/example/summary.html", "--config",
                        f"cycles_mirror={cycles_mirror}"], cwd=work, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-4000:]
    return work / "reports" / "studies" / "example" / "summary.html"


@pytest.fixture(scope="session")
def synth(tmp_path_factory):
    """synth8's nominal derived set, made by the rule scripts' calls (derive_nominal), shared by the
    uncertainty and validation tests: ``(kit, ctx, nominal_dir)``."""
    from pipeline.uncertainty import resampling as unc
    from pipeline.kit.schema import load_kit
    from pipeline.workflow.config import DEFAULTS

    root = Path(__file__).resolve().parent.parent
    kit = load_kit("synth8", root=root)
    ctx = unc.derivation_context(DEFAULTS, kit)
    nominal = unc.derive_nominal(kit, tmp_path_factory.mktemp("nominal"), ctx)
    return kit, ctx, nominal
