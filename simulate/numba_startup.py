"""numba's CPU target without its import-time BLAS probe (about 0.14 s of a new process here).

The first compile or cache load in a process makes numba import its
implementation modules (``numba.core.cpu.CPUContext.load_additional_registries``).
One of them, ``numba.np.arraymath``, probes at import whether a BLAS is
available by importing ``scipy.linalg.cython_blas``, and so the whole of
``scipy.linalg`` (which clones numpy's namespace and so imports ``numpy.f2py``);
the answer only chooses how ``np.correlate`` and ``np.convolve`` take inner
products. The simulator uses neither, and needs no scipy.

:func:`load_arraymath` imports ``numba.np.arraymath`` with that one import
refused (a ``None`` entry in ``sys.modules`` fails it at once, before any
parent package is imported), then sets the probe's flag to what it would have
found: scipy is installed. Everything that uses BLAS (``np.dot``, ``np.linalg``,
and through them ``np.correlate``) imports scipy itself when it is compiled, as
it does anyway, so compiled code is what numba would have made; only the
probe's import is gone. In a process that has already imported
``scipy.linalg`` nothing is done (the probe is then free). Importing this
module does it, once, before the simulator's first run
(:mod:`simulate.core` imports it); it costs about 10 ms, the part of the
import numba pays on the first run anyway.
"""

from __future__ import annotations

import importlib.util
import sys

#: the module numba's probe imports (numba.np.linalg.ensure_blas)
BLAS_PROBE_MODULE = "scipy.linalg.cython_blas"


def load_arraymath() -> bool:
    """Import ``numba.np.arraymath`` without its BLAS probe importing scipy.

    Returns
    -------
    bool
        True when this call imported it so; False when there was nothing to do
        (already imported, or ``scipy.linalg`` already loaded).
    """
    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        return False
    refused = BLAS_PROBE_MODULE not in sys.modules
    if refused:
        sys.modules[BLAS_PROBE_MODULE] = None  # the import raises ImportError without loading scipy
    try:
        from numba.np import arraymath
    finally:
        if refused and sys.modules.get(BLAS_PROBE_MODULE, 0) is None:
            del sys.modules[BLAS_PROBE_MODULE]
    if hasattr(arraymath, "_HAVE_BLAS"):
        # what the probe would have found; the BLAS paths import scipy when they are compiled
        arraymath._HAVE_BLAS = importlib.util.find_spec("scipy") is not None
    return True


load_arraymath()
