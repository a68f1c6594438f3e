"""The calls the step loop makes often update no reference count (numba's ``_nrt=False``).

numba takes a reference to every array a compiled function is passed, on entry, and
drops it on return: two atomic updates per array per call, which its pruning pass
removes only in short straight-line bodies. Three calls of the loop have long bodies:
the audit's checks (:func:`simulate.audit_loop.check_step`, every step of an audited
run, five arrays of engine.nc and its two sums) and the shift controller's decision
(:func:`simulate.shift.decide_gear` and :func:`simulate.shift.choose_gear`, every
decision, eleven arrays). Those updates were a third of an audited run's time and a
tenth of an unaudited one's; the three are compiled without reference counting, which
they can be because they allocate nothing.

What is checked, on the LLVM IR of each function compiled afresh from its source with
its own options: no call of ``NRT_incref`` or ``NRT_decref``; and, so that the check can
be seen to fail, the same function compiled with reference counting does call them.
"""

from __future__ import annotations

import numba
import pytest

from simulate import audit_loop as al
from simulate import compiled, core, shift

REFCOUNT_CALLS = ("@NRT_incref", "@NRT_decref")


def _ir(dispatcher, args, **override) -> str:
    """LLVM IR of ``dispatcher``'s source compiled for the types of ``args``, uncached."""
    options = {**dispatcher.targetoptions, **override}
    options.pop("nopython", None)
    fresh = numba.njit(**options)(dispatcher.py_func)
    fresh.compile(tuple(numba.typeof(a) for a in args))
    return fresh.inspect_llvm(fresh.signatures[0])


def _calls(ir: str) -> list[str]:
    return [name for name in REFCOUNT_CALLS if f"call void {name}(" in ir]


def _model():
    return compiled.example_arguments()[0]


def _choose_gear_args():
    m = _model()
    return (m.scalars, m.ratio, m.e_n, m.e_t, m.e_fuel, m.e_tmax, m.su_p, m.su_v, m.su_len, m.sd_p, m.sd_v,
            m.sd_len, 0, 5.0, 1e4, 1.0, 0.0, 0.0)


def _decide_gear_args():
    m = _model()
    return (m, shift.ControllerState(1e3, 0.0, 1.0), 0, 5.0, 1e4, 100.0, 90.0, 99.0)


def _check_step_args():
    m = _model()
    chk, prev = al.new_state(1)
    step, end, applied, fuel = compiled.example_records()
    return (chk, prev, 0, al.audit_scalars(m.scalars), core._NO_REFERENCE, step, end, applied, fuel)


CASES = {
    "check_step": (al.check_step, _check_step_args),
    "choose_gear": (shift.choose_gear, _choose_gear_args),
    "decide_gear": (shift.decide_gear, _decide_gear_args),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_call_updates_no_reference_count(name):
    dispatcher, args = CASES[name]
    assert dispatcher.targetoptions.get("_nrt") is False, f"{name} is compiled with reference counting"
    assert _calls(_ir(dispatcher, args())) == []


@pytest.mark.parametrize("name", ["check_step", "choose_gear"])
def test_with_reference_counting_the_same_function_does_update_them(name):
    """The probe sees the updates where numba makes them (the check above can fail)."""
    dispatcher, args = CASES[name]
    assert _calls(_ir(dispatcher, args(), _nrt=True)) == list(REFCOUNT_CALLS)

