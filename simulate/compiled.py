"""Compile the step loop ahead of any vehicle: its argument types, without a vehicle's data.

numba compiles the step loop (:func:`simulate.core.loop`, which
:func:`simulate.core.run` and :func:`simulate.core.run_audited` both call, with
arguments of the same types) for the *types* of its arguments
(each array's dtype, rank and layout; each scalar's type), not for their
values, and caches the machine code beside the source. Every model
:func:`simulate.inputs.build_model` makes has the same types: float64
C-ordered arrays of the ranks of :data:`simulate.inputs.MODEL_NDIM` and the
:class:`~simulate.scalars.Scalars` of :func:`~simulate.scalars.build_scalars`
(whose field types come from :class:`~simulate.params.SimulationParameters`,
not from a kit). So the loop can be compiled, and cached, before any derived
file exists: the workflow does it in its first job (``simulator_compile``,
``workflow/rules/simulate.smk``), beside the pipeline's derivations, and the
simulate and study jobs load the cache instead of compiling.
"""

from __future__ import annotations

import numpy as np

from simulate.inputs import MODEL_NDIM, Model
from simulate.params import SimulationParameters
from simulate.scalars import SCALARS, build_scalars


def example_arguments() -> tuple:
    """Arguments of :func:`simulate.core.run` with the types every real run has (values meaningless).

    Returns
    -------
    tuple
        ``(model, sched, sched_dt, phase_bounds_s, opts)``.
    """
    from simulate import core

    arrays = {name: np.zeros((2,) * ndim) for name, ndim in MODEL_NDIM.items()}
    derived = {s.name: 1.0 for s in SCALARS if s.convert is None}
    model = Model(**arrays, scalars=build_scalars(SimulationParameters(), derived, file="simulate.compiled"))
    return model, np.zeros(2), 1.0, np.array([0.0, 1.0]), core.default_options()


def compile_core() -> str:
    """Compile (or load from numba's cache) :func:`simulate.core.loop` for :func:`example_arguments`.

    Returns
    -------
    str
        The compiled signature, as numba writes it.
    """
    import numba

    from simulate import core

    sig = tuple(numba.typeof(a) for a in loop_arguments(*example_arguments()))
    core.loop.compile(sig)
    return str(core.loop.signatures[-1])


def loop_arguments(model, sched, sched_dt, phase_bounds_s, opts) -> tuple:
    """The arguments :func:`simulate.core.run` passes to :func:`simulate.core.loop` for a run.

    An audited run (:func:`simulate.core.run_audited`) passes the same types: its
    ``engine.nc`` reference is the same five float64 arrays as the unaudited
    placeholder, and ``audited`` is a bool either way.
    """
    from simulate import audit_loop, core

    chk, prev = audit_loop.new_state(phase_bounds_s.shape[0] - 1)
    return model, sched, sched_dt, phase_bounds_s, opts, core._NO_REFERENCE, chk, prev, False
