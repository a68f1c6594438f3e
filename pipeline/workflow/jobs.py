"""Glue for Snakemake jobs: logging, clean failure messages, no partial outputs.

Every rule script (``workflow/scripts/<name>.py``) has a ``main(job)``; it runs
either in a process of its own, ``script:`` jobs, whose file ends in
``run(snakemake, main)``, or in Snakemake's own process, ``run:`` jobs, whose
rule calls ``in_process("<name>", ...)`` (see :func:`in_process` for which and
why). Either way the log goes to the rule's ``log:`` file, and a :class:`~pipeline.errors.KitError` or
:class:`~pipeline.errors.PipelineError` (or the simulator's
:class:`~simulate.errors.InputError`, :class:`~simulate.errors.SimulationError`) stops the job with its one-line
message (no traceback into numpy), so the user sees which file, column and
line to fix.

Each job's log ends with its time (the rule's work, wall; the process's CPU, imports
included, or the thread's for a job run in Snakemake's process): where a build's time
goes, without a benchmark file per rule.

Each file is written atomically (:mod:`pipeline.provenance`), and a job that
fails or is interrupted (Ctrl-C, SIGTERM from a scheduler) removes every
output it had already written, so a derived file never stands without its
provenance record and a rerun starts clean.
"""

from __future__ import annotations

import atexit
import gc
import importlib.util
import logging
import signal
import sys
import threading
import time
import types
from collections.abc import Callable
from pathlib import Path

from pipeline.errors import KitError, PipelineError
from simulate.errors import InputError, SimulationError


# At exit, first put every object beyond the cyclic garbage collector's reach (gc.freeze): the
# interpreter's last collections walk them all otherwise. A process that has imported pandas,
# matplotlib, numba and xarray holds a few hundred thousand, and Snakemake's exit took 0.40-0.63 s
# after a build's last job (0.08-0.13 s frozen); a compile job's, about 0.1 s. Every job's outputs
# are written and closed before it returns, so the cycles' finalizers that no longer run at exit
# hold nothing of ours. An atexit function runs before those collections (and logging's flush
# still runs: it is registered earlier, so runs later).
atexit.register(gc.freeze)


class Interrupted(BaseException):
    """SIGTERM, turned into an exception so the job can clean up."""


def _on_sigterm(signum, frame):
    raise Interrupted(f"signal {signum}")


def _remove_outputs(smk) -> None:
    for f in smk.output:
        p = Path(f)
        if p.is_file() or p.is_symlink():
            p.unlink()


def run(smk, main: Callable[[object], None]) -> None:
    """Run a script's ``main(snakemake)`` with logging to its log file."""
    log_path = Path(smk.log[0]) if len(smk.log) else None
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path is not None:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log_path, mode="w", encoding="utf-8"))
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s", handlers=handlers,
                        force=True)
    signal.signal(signal.SIGTERM, _on_sigterm)
    t0 = time.perf_counter()
    try:
        main(smk)
    except (KitError, PipelineError, InputError, SimulationError) as e:
        _remove_outputs(smk)
        logging.getLogger(smk.rule).error("%s", e)
        sys.exit(1)
    except BaseException:
        _remove_outputs(smk)
        raise
    if log_path is not None:  # where a build's time goes: in each job's log, not on the console
        with open(log_path, "a", encoding="utf-8") as f:
            f.write(f"job time: {time.perf_counter() - t0:.2f} s in the rule's work, "
                    f"{time.process_time():.2f} s CPU in this process (imports included)\n")


# ---- jobs run in Snakemake's own process (run: rules)

#: one in-process job at a time: pyplot's figure registry and HDF5 (under netCDF4) are not
#: thread-safe, and the GIL would serialise the jobs' Python anyway
_JOB_LOCK = threading.Lock()
_MAINS: dict[Path, Callable[[object], None]] = {}
SCRIPTS = Path(__file__).resolve().parents[2] / "workflow" / "scripts"


class JobFailed(Exception):
    """A ``run:`` job stopped by a kit or pipeline error: its one-line message, already logged.

    Raised to Snakemake, which records the job as failed and names the rule (a
    :class:`SystemExit`, as a ``script:`` job's process ends, would stop Snakemake's
    own thread instead).
    """


def script_main(script: str) -> Callable[[object], None]:
    """The ``main`` of ``workflow/scripts/<script>.py``, loaded once per process."""
    path = SCRIPTS / f"{script}.py"
    if path not in _MAINS:
        spec = importlib.util.spec_from_file_location(f"workflow_scripts.{script}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        _MAINS[path] = module.main
    return _MAINS[path]


class _ThisThread(logging.Filter):
    """Only the records this job's thread makes, and none of Snakemake's own."""

    def __init__(self):
        super().__init__()
        self.ident = threading.get_ident()

    def filter(self, record):
        return record.thread == self.ident and not record.name.startswith("snakemake")


def in_process(script: str, input, output, params, wildcards, log, rule, threads, config) -> None:
    """Run ``workflow/scripts/<script>.py``'s ``main`` as a ``run:`` job, in Snakemake's process.

    The pipeline's derivations, each a few tenths of a second of work, would
    otherwise each start a Python process and import numpy, pandas, pydantic,
    xarray, scipy and matplotlib again (0.3-1.2 s a job, most of a cold build's
    CPU on two cores); here they are imported once. The default profile sets
    ``force-use-threads`` so Snakemake runs ``run:`` jobs in its own threads
    (without it, or on a cluster, each is a Snakemake process of its own, and
    runs the same ``main``). Jobs in this process take turns (one lock): the
    figures' pyplot and netCDF4's HDF5 are not thread-safe. The numba compile
    and the report stay ``script:`` jobs, processes of their own: the compile
    runs beside the derivations on the other core, and the report forks
    workers, which a process with threads must not.

    Parameters
    ----------
    script : str
        The script's name, without ``.py``.
    input, output, params, wildcards, log, rule, threads, config
        The ``run:`` block's own names, passed as the job ``main`` reads them
        (as ``snakemake.input`` and so on in a ``script:`` job).
    """
    job = types.SimpleNamespace(input=input, output=output, params=params, wildcards=wildcards, log=log,
                                rule=rule, threads=threads, config=config)
    with _JOB_LOCK:
        _run_here(job, script_main(script))


def _run_here(smk, main: Callable[[object], None]) -> None:
    log_path = Path(smk.log[0]) if len(smk.log) else None
    mine = _ThisThread()
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path is not None:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log_path, mode="w", encoding="utf-8"))
    root = logging.getLogger()
    for h in handlers:
        h.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        h.addFilter(mine)
        root.addHandler(h)
    if root.level > logging.INFO:
        root.setLevel(logging.INFO)  # the jobs' INFO lines; only the handlers above take them
    t0, c0 = time.perf_counter(), time.thread_time()
    try:
        try:
            main(smk)
        except (KitError, PipelineError, InputError, SimulationError) as e:
            _remove_outputs(smk)
            logging.getLogger(smk.rule).error("%s", e)
            raise JobFailed(str(e)) from None
        except BaseException:
            _remove_outputs(smk)
            raise
    finally:
        for h in handlers:
            root.removeHandler(h)
            h.close()
    if log_path is not None:
        with open(log_path, "a", encoding="utf-8") as f:
            f.write(f"job time: {time.perf_counter() - t0:.2f} s in the rule's work, "
                    f"{time.thread_time() - c0:.2f} s CPU in this thread (in Snakemake's process)\n")
