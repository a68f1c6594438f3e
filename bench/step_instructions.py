"""Instructions a simulator step executes, counted by valgrind's callgrind: a measure without timing noise.

    python bench/step_instructions.py [--root .] [--vehicle malibu] [--test-weight fuel_economy] [--cycle udds]

Run as is, it starts itself again under ``valgrind --tool=callgrind --instr-atstart=no``, with a small
helper library (compiled here with gcc from valgrind's ``callgrind.h``) whose client requests switch the
counting on after the model is loaded and the loop has run once, then dump the counts after the
audited runs and after the bare runs. It prints the instructions per step of each and the share of the
largest functions (the step loop itself, the audit's checks, the shift decision; the JIT code has no
symbols, so they are named by rank). Needs ``valgrind`` and ``gcc`` (Debian: ``apt-get install
valgrind gcc``) and the vehicle's ``derived/`` folder.

Valgrind reports a generic CPU (``haswell``) to LLVM, so numba runs the loop compiled for that CPU, not
the host's: the counts are of that code, close to the host's but not its bytes. That code is compiled
first, natively (``NUMBA_CPU_NAME`` and ``NUMBA_CPU_FEATURES`` set to what valgrind reports; about 20 s,
or nothing when numba's cache has it), so valgrind loads it from the cache instead of compiling it
under valgrind (many minutes). Compare counts with
counts, never with timings of the host's code. The time per step is about the count over the
instructions a cycle the CPU retires (about 3.6 to 3.9 here: 1,546 instructions a bare step in
173 ns at 2.45 GHz).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HELPER_C = """#include <valgrind/callgrind.h>
void cg_start(void) { CALLGRIND_START_INSTRUMENTATION; }
void cg_zero(void) { CALLGRIND_ZERO_STATS; }
void cg_dump(const char *label) { CALLGRIND_DUMP_STATS_AT(label); }
"""
INNER = "STEP_INSTRUCTIONS_HELPER"


def _measure(args) -> None:
    """Under callgrind: load the vehicle, run once uncounted, then count ``repeats`` audited and bare runs."""
    import ctypes

    import numpy as np

    from simulate import audit, core, inputs

    cg = ctypes.CDLL(os.environ[INNER])
    root = Path(args.root)
    setup, params, derived = inputs.load_vehicle(root / "derived" / args.vehicle)
    model = derived.model(setup, args.test_weight, params)
    sdt, sched = inputs.read_cycle(inputs.cycle_path(setup, args.cycle, root / "derived" / "cycles"))
    bounds = np.asarray(setup.cycles[args.cycle], dtype=float)
    ref = audit.read_engine_reference(derived.files["engine"])
    opts = core.default_options(trace_every=max(1, round(0.1 / model.scalars.step_s)))
    core.run_audited(model, ref.arrays, sched, sdt, bounds, opts)
    core.run(model, sched, sdt, bounds, opts)
    cg.cg_start()
    cg.cg_zero()
    for _ in range(args.repeats):
        core.run_audited(model, ref.arrays, sched, sdt, bounds, opts)
    cg.cg_dump(b"audited")
    for _ in range(args.repeats):
        core.run(model, sched, sdt, bounds, opts)
    cg.cg_dump(b"bare")
    print(int(round(bounds[-1] / model.scalars.step_s)))


def _per_function(path: Path) -> dict[str, int]:
    """Self instructions per function of one callgrind dump (the ``fn=`` blocks' cost lines)."""
    names, fn, out, skip = {}, None, {}, False
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        m = re.match(r"^fn=\((\d+)\)(?: (.*))?$", line)
        if m:
            names.setdefault(m.group(1), m.group(2) or m.group(1))
            fn = names[m.group(1)]
            continue
        if line.startswith("calls="):
            skip = True  # the next cost line is the call's inclusive cost
            continue
        m = re.match(r"^(?:0x[0-9a-f]+|[+-]\d+|\*)?\s*(?:\S+\s+)?(\d+)$", line)
        if m and fn is not None and line[:1] in "0123456789+-*":
            if skip:
                skip = False
                continue
            out[fn] = out.get(fn, 0) + int(m.group(1))
    return out


def _valgrind_cpu() -> dict[str, str]:
    """``NUMBA_CPU_NAME`` and ``NUMBA_CPU_FEATURES`` as numba finds them in a process under valgrind."""
    r = subprocess.run(["valgrind", "-q", sys.executable, "-c",
                        "import llvmlite.binding as ll\nfrom numba.core.codegen import get_host_cpu_features\n"
                        "print(ll.get_host_cpu_name())\nprint(get_host_cpu_features())"],
                       capture_output=True, text=True, check=True)
    name, features = [line for line in r.stdout.splitlines() if line.strip()][-2:]
    return {"NUMBA_CPU_NAME": name.strip(), "NUMBA_CPU_FEATURES": features.strip()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python bench/step_instructions.py", description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=".", help="project folder holding derived/")
    ap.add_argument("--vehicle", default="malibu")
    ap.add_argument("--test-weight", default="fuel_economy")
    ap.add_argument("--cycle", default="udds")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args(argv)
    if INNER in os.environ:
        _measure(args)
        return 0
    cpu = _valgrind_cpu()
    subprocess.run([sys.executable, "-c", "from simulate import compiled\n"
                    "for p in compiled.PARTS: compiled.compile_part(p)\ncompiled.compile_core()"],
                   env={**os.environ, **cpu}, check=True)
    with tempfile.TemporaryDirectory(prefix="step_instructions_") as tmp:
        tmp = Path(tmp)
        (tmp / "cg.c").write_text(HELPER_C)
        subprocess.run(["gcc", "-O1", "-shared", "-fPIC", "-o", str(tmp / "libcg.so"), str(tmp / "cg.c")], check=True)
        env = {**os.environ, INNER: str(tmp / "libcg.so"), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
               "NUMBA_NUM_THREADS": "1", **cpu}
        out = tmp / "callgrind.out"
        r = subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", f"--callgrind-out-file={out}",
                            sys.executable, str(Path(__file__).resolve()), *(argv if argv is not None else sys.argv[1:])],
                           env=env, capture_output=True, text=True)
        if r.returncode != 0:
            sys.stderr.write(r.stderr[-3000:])
            return r.returncode
        steps = int(r.stdout.split()[-1]) * args.repeats
        print(f"{args.vehicle} {args.test_weight} {args.cycle}: {steps // args.repeats} steps, {args.repeats} run(s) "
              "each; instructions a step (callgrind, the loop compiled for valgrind's CPU)")
        for label, part in (("audited", 1), ("bare", 2)):
            fns = _per_function(Path(f"{out}.{part}"))
            total = sum(fns.values())
            top = sorted(fns.values(), reverse=True)[:3]
            print(f"  {label:8s} {total / steps:8.1f}   largest functions: "
                  + ", ".join(f"{n / steps:.1f}" for n in top))
    return 0


if __name__ == "__main__":
    sys.exit(main())
