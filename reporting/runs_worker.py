"""A process that draws runs' sections for the report (:func:`reporting.build.drawing_figures`).

Started as ``python -m reporting.runs_worker`` by a report running in a process
with threads (Snakemake's), where forking is unsafe. It reads a pickled list of
``(index, item)`` from stdin, draws each item with
:func:`reporting.runs.run_section` and writes the pickled list of
``(index, section)`` to stdout. Anything else the drawing prints goes to stderr,
so stdout carries the result only.

Unlike a ``multiprocessing`` worker (spawned, or forked by a fork server), it
does not import the parent's ``__main__``: in Snakemake's process that is
Snakemake's command line, 0.5-0.75 s of imports in every worker.
"""

from __future__ import annotations

import os
import pickle
import sys


def main() -> None:
    out = sys.stdout.buffer
    sys.stdout = sys.stderr  # stdout is the result's channel
    items = pickle.load(sys.stdin.buffer)
    from reporting.runs import run_section

    sections = [(i, run_section(item)) for i, item in items]
    pickle.dump(sections, out, protocol=pickle.HIGHEST_PROTOCOL)
    out.flush()
    sys.stderr.flush()
    # done: end as a multiprocessing worker does, without the interpreter's teardown (its last
    # garbage collections over matplotlib's, pandas' and xarray's objects, 0.1-0.3 s the report waited for)
    os._exit(0)


if __name__ == "__main__":
    main()
