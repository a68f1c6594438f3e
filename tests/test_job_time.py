"""Each job's log ends with its time (pipeline.workflow.run), so a build's time can be read from logs/."""

from __future__ import annotations

import logging
import re
import types

import pytest

from pipeline.errors import PipelineError
from pipeline.workflow import run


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
