"""Rule simulator_compile: numba compiles the step loop (or loads its cache) before any derived file exists.

The stamp records what was compiled: the signature, numba's version and the
SHA-256 of each source the compiled code depends on.
"""

import hashlib
import json
import logging
import time

import numba

from pipeline.workflow import run
from simulate.compiled import compile_core
from simulate.files import atomic_path


def main(smk):
    t0 = time.perf_counter()
    signature = compile_core()
    logging.getLogger("simulator_compile").info("simulate.core.run %s in %.1f s", signature,
                                                time.perf_counter() - t0)
    stamp = {"function": "simulate.core.run", "signature": signature, "numba": numba.__version__,
             "sources": {p: hashlib.sha256(open(p, "rb").read()).hexdigest() for p in smk.input.code}}
    with atomic_path(smk.output.stamp) as tmp:
        tmp.write_text(json.dumps(stamp, indent=1, sort_keys=True) + "\n", encoding="utf-8")


run(snakemake, main)  # noqa: F821
