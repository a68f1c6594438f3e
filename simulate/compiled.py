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


#: the loop's callees that are real calls, compiled apart in two groups side by side (rule
#: simulator_compile_part), before the loop itself: the audit's checks (``check_step``) and the
#: run's allocation; the run's start, the shift controller's decisions and the trace's rows; and,
#: split between the two, the table lookups the loop calls (``simulate.lookup``)
PARTS = ("audit", "gears")


def part_arguments(part: str) -> list[tuple]:
    """The callees of one part and arguments with the types the loop calls them with.

    Parameters
    ----------
    part : str
        One of :data:`PARTS`.

    Returns
    -------
    list of (dispatcher, tuple)
        Each compiled function and example arguments (values meaningless). The types are
        those :func:`simulate.core.loop` passes: ``tests/test_compiled.py`` checks that
        compiling the loop after these adds no second specialisation of any of them.
    """
    from simulate import audit_loop, core, shift
    from simulate import lookup as lk

    model, sched, _, phase_bounds_s, opts = example_arguments()
    p, x = model.scalars, 0.5
    a1, a2, a3 = np.zeros(2), np.zeros((2, 2)), np.zeros((2, 2, 2))
    step, end, applied, fuel = example_records()
    if part == "audit":
        chk, prev = audit_loop.new_state(phase_bounds_s.shape[0] - 1)
        p_audit = audit_loop.AuditScalars(*(getattr(p, f) for f in audit_loop.AuditScalars._fields))
        # chk, prev, segment, scalars, engine.nc, and the step's records
        check = (chk, prev, 0, p_audit, core._NO_REFERENCE, step, end, applied, fuel)
        # and the table lookups the loop itself calls, half here and half in "gears"
        return [(audit_loop.new_state, (1,)), (audit_loop.audit_scalars, (p,)), (audit_loop.check_step, check),
                (core.allocate, (x, phase_bounds_s, opts)),
                (lk.at3, (a3, 1, 1, x, 1, x)), (lk.slope, (a1, a1, 1, x))]
    if part == "gears":
        extra = core.TraceExtra(x, x, x, x, x, x, x, x, True)
        controller = shift.ControllerState(x, x, x)
        return [(core.initial_state, (model, p, opts, False, sched)),
                (shift.decide_gear, (model, controller, 1, x, x, x, x, x)),
                (core.record, (np.zeros((2, 2)), 0, step, applied, fuel, extra)),
                (lk.interp1_row_near, (a2, a2, a1, 1, x, 1)), (lk.locate_near, (a1, 1, x, 1)),
                (lk.same_grid, (a1, a1))]
    raise ValueError(f"no compile part {part!r}: one of {', '.join(PARTS)}")


def example_records() -> tuple:
    """A :data:`~simulate.records.Step`, :data:`~simulate.records.StepEnd`, :data:`~simulate.records.Applied`
    and :data:`~simulate.records.Fuel` with the field types the loop gives them (values meaningless)."""
    from simulate.records import Applied, Fuel, Step, StepEnd

    x = 0.5
    step = Step(x, x, False, False, x, x, x, x, 1, x, False, False)
    return step, StepEnd(x, x, x), Applied(*(x,) * len(Applied._fields)), Fuel(x, x, x, x, False)


def compile_part(part: str) -> list[str]:
    """Compile (or load from numba's cache) the functions of one of :data:`PARTS`.

    Returns
    -------
    list of str
        ``"<module>.<function> <signature>"`` of each.
    """
    import numba

    done = []
    for fn, args in part_arguments(part):
        fn.compile(tuple(numba.typeof(a) for a in args))
        done.append(f"{fn.py_func.__module__}.{fn.py_func.__name__} {fn.signatures[-1]}")
    return done


def loop_arguments(model, sched, sched_dt, phase_bounds_s, opts) -> tuple:
    """The arguments :func:`simulate.core.run` passes to :func:`simulate.core.loop` for a run.

    An audited run (:func:`simulate.core.run_audited`) passes the same types: its
    ``engine.nc`` reference is the same five float64 arrays as the unaudited
    placeholder, and ``audited`` is a bool either way.
    """
    from simulate import audit_loop, core

    chk, prev = audit_loop.new_state(phase_bounds_s.shape[0] - 1)
    return model, sched, sched_dt, phase_bounds_s, opts, core._NO_REFERENCE, chk, prev, False
