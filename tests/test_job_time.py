"""Each job's log ends with its time (pipeline.workflow.jobs.run), so a build's time can be read from logs/."""

from __future__ import annotations

import logging
import re
import types

import pytest

from pipeline.errors import PipelineError
from pipeline.workflow.jobs import run


def _smk(tmp_path):
    out = tmp_path / "out.txt"
    return types.SimpleNamespace(log=[str(tmp_path / "logs" / "job.log")], output=[str(out)], rule="demo"), out


def test_a_finished_job_logs_its_time_last(tmp_path):
    smk, out = _smk(tmp_path)

    def main(s):
        logging.getLogger("demo").info("working")
        out.write_text("done", encoding="utf-8")

    run(smk, main)
    lines = (tmp_path / "logs" / "job.log").read_text(encoding="utf-8").splitlines()
    assert lines[0] == "INFO demo: working"
    assert re.fullmatch(r"job time: \d+\.\d\d s in the rule's work, \d+\.\d\d s CPU in this process "
                        r"\(imports included\)", lines[-1])


def test_a_failed_job_logs_its_error_not_a_time(tmp_path):
    smk, out = _smk(tmp_path)

    def main(s):
        out.write_text("half", encoding="utf-8")
        raise PipelineError("somefile.csv", "cannot be used")

    with pytest.raises(SystemExit):
        run(smk, main)
    text = (tmp_path / "logs" / "job.log").read_text(encoding="utf-8")
    assert "cannot be used" in text and "job time" not in text
    assert not out.exists()


def test_an_in_process_job_logs_its_own_lines_only(tmp_path):
    """A run: job (Snakemake's thread): its log takes its thread's records, not another thread's."""
    import threading

    from pipeline.workflow.jobs import _run_here

    smk, out = _smk(tmp_path)
    started, done = threading.Event(), threading.Event()

    def other():
        started.wait(5)
        logging.getLogger("elsewhere").info("another thread's line")
        done.set()

    def main(s):
        started.set()
        done.wait(5)
        logging.getLogger("demo").info("working")
        out.write_text("done", encoding="utf-8")

    t = threading.Thread(target=other)
    t.start()
    _run_here(smk, main)
    t.join()
    lines = (tmp_path / "logs" / "job.log").read_text(encoding="utf-8").splitlines()
    assert lines[0] == "INFO demo: working" and len(lines) == 2
    assert re.fullmatch(r"job time: \d+\.\d\d s in the rule's work, \d+\.\d\d s CPU in this thread "
                        r"\(in Snakemake's process\)", lines[-1])
    log = str((tmp_path / "logs" / "job.log").resolve())
    assert not any(getattr(h, "baseFilename", None) == log for h in logging.getLogger().handlers)  # gone with it


def test_an_in_process_failure_names_the_problem_and_leaves_no_output(tmp_path):
    from pipeline.workflow.jobs import JobFailed, _run_here

    smk, out = _smk(tmp_path)

    def main(s):
        out.write_text("half", encoding="utf-8")
        raise PipelineError("somefile.csv", "cannot be used")

    with pytest.raises(JobFailed, match="somefile.csv: cannot be used"):
        _run_here(smk, main)
    text = (tmp_path / "logs" / "job.log").read_text(encoding="utf-8")
    assert "ERROR demo: somefile.csv: cannot be used" in text and "job time" not in text
    assert not out.exists()


def test_a_job_process_and_the_simulator_command_freeze_their_heap_at_exit():
    """pipeline.workflow.jobs and ``python -m simulate`` freeze every object at exit (the last
    collections then skip them: a faster exit).

    A function registered before the import runs after the workflow's (atexit runs last in,
    first out) and sees the frozen count; a control process without the import sees none.
    """
    import subprocess
    import sys

    probe = ("import atexit, gc\n"
             "atexit.register(lambda: print('frozen', gc.get_freeze_count() > 0))\n"
             "{}\n")
    seen = {}
    for name, body in (("workflow", "import pipeline.workflow.jobs"), ("simulate", "import simulate.__main__"),
                       ("control", "import logging")):
        out = subprocess.run([sys.executable, "-c", probe.format(body)], capture_output=True, text=True,
                             check=True)
        seen[name] = out.stdout.strip()
    assert seen == {"workflow": "frozen True", "simulate": "frozen True", "control": "frozen False"}
