"""A new process running one simulation loads only what the run needs (``python -m simulate bench``: cold).

A simulate or study job is a new process: its imports and numba's cache load
are paid by every job (about 1.3 s of a one-cycle run before issue 14's work,
0.8 s after). Two imports the run does not need were most of the difference:
pandas (the audit module imported it for its tables) and ``scipy.linalg``
(numba's BLAS probe, :mod:`simulate.numba_startup`).

What is checked, each in a new process: an audited run of the synthetic
vehicle (tests/simfixtures.py) on a schedule read from a file imports neither;
numba then still reports the BLAS that scipy provides, a BLAS-backed function
(``np.correlate``) compiles and agrees with numpy's, and ``scipy.linalg``
imports as usual; where ``scipy.linalg`` was already loaded, nothing is done.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import simfixtures as fx

ROOT = Path(__file__).resolve().parents[1]
#: loaded by the tables, the traces and numba's BLAS probe; none needed by a run
NOT_NEEDED = ("pandas", "xarray", "scipy.linalg", "numpy.f2py")


def _python(code: str) -> str:
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    return r.stdout.strip()


def test_an_audited_run_imports_neither_pandas_nor_scipy(tmp_path):
    folder = fx.write_derived(tmp_path / "derived")
    schedule = tmp_path / "cycle.csv"
    schedule.write_text("time_s,speed_mph\n0,0\n1,3.5\n2,7\n3,7\n", encoding="utf-8")
    out = _python(f"""
import sys
import numpy as np
from simulate import audit, core, inputs
from simulate.params import SimulationParameters
setup = eval({repr(fx.SETUP)!r}, {{"VehicleSetup": inputs.VehicleSetup}})
p = SimulationParameters()
model = inputs.load_derived({str(folder)!r}, setup, p).model(setup, "heavy", p)
sdt, sched = inputs.read_cycle({str(schedule)!r})
ref = audit.read_engine_reference({str(folder / "engine.nc")!r})
acc, trace, chk = core.run_audited(model, ref.arrays, sched, sdt, np.array([0.0, 3.0]), core.default_options())
assert acc.shape[0] == 1 and chk.shape[0] == 1
print(" ".join(m for m in {NOT_NEEDED!r} if m in sys.modules) or "none")
""")
    assert out == "none", f"a run imported {out}"


def test_numba_still_has_blas_after_the_probe_is_skipped():
    out = _python("""
import sys
import numpy as np
from numba import njit
from simulate import numba_startup
from numba.np import arraymath
skipped = "scipy.linalg" not in sys.modules
correlate = njit(lambda a, v: np.correlate(a, v))
a, v = np.linspace(-1.0, 2.0, 7), np.array([0.5, -0.25, 2.0])
agrees = np.allclose(correlate(a, v), np.correlate(a, v), rtol=1e-14, atol=0)
import scipy.linalg.cython_blas
print(skipped, arraymath._HAVE_BLAS, agrees)
""")
    assert out == "True True True"


def test_nothing_is_done_where_scipy_linalg_is_loaded():
    out = _python("""
import sys
import scipy.linalg
from simulate import numba_startup
print("numba.np.arraymath" in sys.modules, numba_startup.load_arraymath())
""")
    assert out == "False False"
