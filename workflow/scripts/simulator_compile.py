"""Rules simulator_compile_part and simulator_compile: numba compiles the step loop (or loads its
cache) before any derived file exists.

``params.part`` names a group of the loop's callees (``simulate.compiled.PARTS``), compiled
beside the other group; empty, the loop itself, which then loads its callees from the cache
the part jobs wrote. The stamp records what was compiled: the signatures, numba's version and
the SHA-256 of each source the compiled code depends on.
"""

import hashlib
import json
import logging
import time

import numba

from pipeline.workflow.jobs import run
from simulate.compiled import compile_core, compile_part
from simulate.files import atomic_path


def main(smk):
    t0 = time.perf_counter()
    part = smk.params.part
    compiled = compile_part(part) if part else [f"simulate.core.loop {compile_core()}"]
    # the names on the console; their signatures in the stamp
    logging.getLogger(smk.rule).info("%s compiled in %.1f s", ", ".join(c.split(" ", 1)[0] for c in compiled),
                                     time.perf_counter() - t0)
    stamp = {"part": part or "loop", "compiled": compiled, "numba": numba.__version__,
             "sources": {p: hashlib.sha256(open(p, "rb").read()).hexdigest() for p in smk.input.code}}
    with atomic_path(smk.output.stamp) as tmp:
        tmp.write_text(json.dumps(stamp, indent=1, sort_keys=True) + "\n", encoding="utf-8")


run(snakemake, main)  # noqa: F821
