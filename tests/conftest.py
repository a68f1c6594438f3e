import os
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from datapaths import CYCLES_MIRROR, require_cycles_mirror  # noqa: E402


def pytest_sessionstart(session):
    """Compile the simulator's step loop into numba's cache in this checkout before any test runs.

    Many tests build a copy of the project (``shutil.copytree`` keeps the mtimes, so the copy's
    ``simulate/__pycache__`` stays valid): a copy made while this checkout's cache is empty compiles
    the loop again, about 45 s of CPU each on a clean clone. Done here once, by the calls of the rules
    ``simulator_compile_part`` (the parts side by side) and ``simulator_compile``, in subprocesses so
    that pytest's own process does not import numba. In the pytest-xdist controller, or in a run
    without xdist; not again in each worker. A warm cache makes it a load of a few seconds.
    """
    import subprocess

    if hasattr(session.config, "workerinput"):
        return
    names = subprocess.run([sys.executable, "-c", "from simulate.compiled import PARTS; print(*PARTS)"], cwd=ROOT,
                           capture_output=True, text=True)
    if names.returncode != 0:
        pytest.exit(f"simulate.compiled does not import:\n{names.stderr[-4000:]}", returncode=1)
    part = "import sys; from simulate.compiled import compile_part; compile_part(sys.argv[1])"
    steps = [[[sys.executable, "-c", part, name] for name in names.stdout.split()],
             [[sys.executable, "-c", "from simulate.compiled import compile_core; compile_core()"]]]
    for step in steps:
        procs = [subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
                 for cmd in step]
        for cmd, proc in zip(step, procs):
            out = proc.communicate()[0]
            if proc.returncode != 0:
                pytest.exit(f"compiling the simulator for the tests failed ({' '.join(cmd[1:])}):\n{out[-4000:]}",
                            returncode=1)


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


#: session fixtures that build something expensive; their users share one pytest-xdist worker
SHARED_BUILDS = {"malibu_report": "malibu_report", "example_study_page": "malibu_report", "synth": "synth"}


def pytest_collection_modifyitems(config, items):
    """Groups for ``pytest -n N --dist loadgroup`` (make test): each test runs on the worker of its group,
    so a fixture that builds a project is built once, not once per worker.

    The users of a shared session build (``SHARED_BUILDS``) form one group each; a test of
    ``test_synthetic_e2e`` joins the group of its kit (the module fixture ``project`` builds one kit per
    parameter); any other test joins its module's group, for the module-scoped fixtures. Without xdist
    the marks do nothing.

    A group's name holds no ``]``: xdist reads ``<nodeid>@<group>`` as a group only where the ``@``
    comes after the last ``]`` (``LoadGroupScheduling._split_scope``), so ``e2e[5-speed]`` would make every
    test a group of its own and build the kit once per worker. xdist starts the groups with the most
    tests first (its ``--loadscope-reorder``).
    """
    for item in items:
        params = item.callspec.params if hasattr(item, "callspec") else {}
        item.add_marker(pytest.mark.xdist_group(xdist_group(item.module.__name__, getattr(item, "fixturenames", ()),
                                                            params)))


def xdist_group(module: str, fixtures, params) -> str:
    """The xdist group of a test in ``module`` using ``fixtures`` with the parameters ``params``
    (:func:`pytest_collection_modifyitems`)."""
    shared = sorted({SHARED_BUILDS[n] for n in set(fixtures) & SHARED_BUILDS.keys()})
    if shared:
        return shared[0]
    if module == "test_synthetic_e2e" and "project" in params:
        return f"test_synthetic_e2e-{params['project']}"
    return module
