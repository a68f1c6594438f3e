"""Glue for Snakemake scripts: logging, clean failure messages, no partial outputs.

Every script ends in ``run(snakemake, main)``: the log goes to the rule's
``log:`` file, and a :class:`~pipeline.errors.KitError` or
:class:`~pipeline.errors.PipelineError` (or the simulator's
:class:`~simulate.errors.InputError`, :class:`~simulate.errors.SimulationError`) stops the job with its one-line
message (no traceback into numpy), so the user sees which file, column and
line to fix.

Each job's log ends with its time (the rule's work, wall; the process's CPU, imports
included): where a build's time goes, without a benchmark file per rule.

Each file is written atomically (:mod:`pipeline.provenance`), and a job that
fails or is interrupted (Ctrl-C, SIGTERM from a scheduler) removes every
output it had already written, so a derived file never stands without its
provenance record and a rerun starts clean.
"""

from __future__ import annotations

import logging
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path

from pipeline.errors import KitError, PipelineError
from simulate.errors import InputError, SimulationError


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
