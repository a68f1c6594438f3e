"""The step loop compiled ahead of any vehicle (simulate.compiled, rule simulator_compile).

What is checked: the arguments ``compile_core`` compiles for have exactly the
numba types of a real run's (a synthetic vehicle built by the pipeline's own
readers, tests/simfixtures.py; a sweep variant of it), so the simulate and
study jobs load the cache the compile job wrote and never compile again; and
the workflow orders the compile job before every job that runs the loop.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from simulate import compiled, core, inputs
from simulate.params import SimulationParameters
from simulate.sweep import vary_model

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def real_arguments(tmp_path_factory):
    """A run of the synthetic vehicle on a schedule read from a file, as results.simulate_run makes it."""
    import simfixtures as fx

    folder = tmp_path_factory.mktemp("derived")
    p = SimulationParameters()
    model = inputs.load_derived(fx.write_derived(folder), fx.SETUP, p).model(fx.SETUP, "heavy", p)
    schedule = folder / "cycle.csv"
    schedule.write_text("time_s,speed_mph\n0,0\n1,3.5\n2,7\n", encoding="utf-8")
    sdt, sched = inputs.read_cycle(schedule)
    return model, sched, sdt, np.asarray([0.0, 2.0], dtype=float), core.default_options(trace_every=1)


def _types(args):
    return tuple(numba.typeof(a) for a in args)


def test_example_arguments_have_the_types_of_a_real_run(real_arguments):
    assert _types(compiled.example_arguments()) == _types(real_arguments)


def test_a_sweep_variant_has_the_same_types(real_arguments):
    import simfixtures as fx

    model = vary_model(real_arguments[0], fx.SETUP.gear_ratios, road_load_scale=0.9, displacement_scale=1.2,
                       final_drive_ratio=3.0, shift_strategy="table")
    assert _types(compiled.example_arguments()) == _types((model, *real_arguments[1:]))


def test_every_model_array_is_declared_with_its_rank(real_arguments):
    """MODEL_NDIM names every array field of Model, with the rank build_model gives it."""
    model = real_arguments[0]
    arrays = [f for f in inputs.Model._fields if f != "scalars"]
    assert sorted(inputs.MODEL_NDIM) == sorted(arrays)
    assert {f: getattr(model, f).ndim for f in arrays} == inputs.MODEL_NDIM


def test_a_real_run_after_compile_core_adds_no_specialisation(real_arguments):
    """In a new process: compile_core, then a real run unaudited and audited; the loop holds one signature."""
    code = (
        "import sys; sys.path.insert(0, 'tests')\n"
        "import numpy as np\n"
        "import simfixtures as fx, tempfile\n"
        "from pathlib import Path\n"
        "from simulate import audit, compiled, core, inputs\n"
        "from simulate.params import SimulationParameters\n"
        "compiled.compile_core()\n"
        "p = SimulationParameters()\n"
        "d = fx.write_derived(Path(tempfile.mkdtemp()))\n"
        "m = inputs.load_derived(d, fx.SETUP, p).model(fx.SETUP, 'heavy', p)\n"
        "core.run(m, np.zeros(3), 1.0, np.array([0.0, 2.0]), core.default_options())\n"
        "ref = audit.read_engine_reference(d / 'engine.nc').arrays\n"
        "core.run_audited(m, ref, np.zeros(3), 1.0, np.array([0.0, 2.0]), core.default_options())\n"
        "print(len(core.loop.signatures))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().splitlines()[-1] == "1"


def test_the_compile_job_comes_before_the_loop_jobs():
    """The rule graph has an edge from simulator_compile to simulate_malibu and to study_batch, and one
    from simulator_compile_part (the loop's callees) to simulator_compile."""
    exe = Path(sys.executable).with_name("snakemake")
    dag = subprocess.run([str(exe), "--forceall", "--rulegraph", "dot", "reports/studies/example/summary.html",
                          "reports/malibu/results.csv"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert dag.returncode == 0, dag.stderr[-3000:]
    edges = dag.stdout
    ids = {}
    for line in edges.splitlines():
        if "label = \"" in line:
            node = line.strip().split("[")[0].strip()
            ids[line.split('label = "')[1].split('"')[0]] = node
    for rule in ("simulate_malibu", "study_batch"):
        assert f"{ids['simulator_compile']} -> {ids[rule]}" in edges, (rule, edges)
    assert f"{ids['simulator_compile_part']} -> {ids['simulator_compile']}" in edges, edges


@pytest.fixture(scope="module")
def loop_after_parts(tmp_path_factory):
    """As the workflow does it, under an empty numba cache: one process compiles the parts
    (simulate.compiled.PARTS), another the loop, with numba's cache debugging on. Returns the loop
    process's ``(stats, log)``: each part function's and the loop's cache hits and misses, and
    numba's log of what it saved. One compile shared by the two tests below."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path_factory.mktemp("numba") / "cache")}
    parts = "from simulate import compiled\nfor part in compiled.PARTS:\n    compiled.compile_part(part)\n"
    r = subprocess.run([sys.executable, "-c", parts], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    loop = ("from simulate import compiled, core\n"
            "compiled.compile_core()\n"
            "for part in compiled.PARTS:\n"
            "    for fn, _ in compiled.part_arguments(part):\n"
            "        print('STATS', fn.py_func.__name__, sum(fn.stats.cache_hits.values()),"
            " sum(fn.stats.cache_misses.values()))\n"
            "print('STATS loop', sum(core.loop.stats.cache_hits.values()), sum(core.loop.stats.cache_misses.values()))\n")
    r = subprocess.run([sys.executable, "-c", loop], cwd=ROOT, env={**env, "NUMBA_DEBUG_CACHE": "1"},
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    log = (r.stdout + r.stderr).splitlines()
    stats = {name: (int(hits), int(misses))
             for _, name, hits, misses in (ln.split() for ln in log if ln.startswith("STATS "))}
    return stats, log


def test_the_loop_compiled_after_its_parts_loads_every_part_from_the_cache(loop_after_parts):
    """The loop's process must find every part function in numba's cache (no miss): a part compiled for
    other types than the loop calls it with would be compiled again there, and the compile's
    longest path would be the whole compile again.
    """
    counts = dict(loop_after_parts[0])
    assert counts.pop("loop") == (0, 1)  # the loop itself was compiled here
    assert len(counts) >= 6
    assert all(hits >= 1 and misses == 0 for hits, misses in counts.values()), counts


def test_the_loop_job_compiles_the_loop_and_nothing_else(loop_after_parts):
    """After the parts, the loop's process writes one function to numba's cache: the loop.

    numba's cache debugging prints each function it compiles and saves; a callee the
    parts missed (a table lookup, or a second specialisation of one for another argument
    type, such as the literal 0 an index started from) is compiled in the loop's job, on
    the compile's longest path.
    """
    saved = sorted({Path(ln.split("data saved to ", 1)[1].strip().strip("'")).name.split("-")[0]
                    for ln in loop_after_parts[1] if "data saved to " in ln})
    assert saved == ["core.loop"], saved


def test_the_rules_compile_the_parts_compiled_names():
    """workflow/rules/simulate.smk's COMPILE_PARTS are simulate.compiled.PARTS (the rule file cannot import it)."""
    text = (ROOT / "workflow" / "rules" / "simulate.smk").read_text(encoding="utf-8")
    start = text.index("COMPILE_PARTS = [")
    assert tuple(ast.literal_eval(text[start + len("COMPILE_PARTS = "):text.index("]", start) + 1])) == compiled.PARTS
