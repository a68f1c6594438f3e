"""The pytest-xdist groups of ``make test`` (tests/conftest.py): each is a group xdist can read."""

import pytest

from conftest import xdist_group


def _read_by_xdist(nodeid: str, group: str) -> str:
    """The scope xdist's ``LoadGroupScheduling._split_scope`` gives ``<nodeid>@<group>`` (xdist 3.x):
    the group only where the ``@`` comes after the last ``]``, else the test alone."""
    full = f"{nodeid}@{group}"
    return full.split("@")[-1] if full.rfind("@") > full.rfind("]") else full


@pytest.mark.parametrize("kit", ["synth8", "5-speed", "10-speed"])
def test_a_kits_tests_share_one_group_xdist_can_read(kit):
    """Two tests of test_synthetic_e2e on one kit (the module fixture ``project`` builds it) fall in one
    group as xdist reads it, so the kit is built on one worker, not on both."""
    scopes = {_read_by_xdist(f"tests/test_synthetic_e2e.py::{name}[{kit}]",
                             xdist_group("test_synthetic_e2e", ["project", "cycles_mirror"], {"project": kit}))
              for name in ("test_workflow_wrote_every_input", "test_inertia_recovered")}
    assert len(scopes) == 1, scopes


def test_shared_builds_and_modules_have_their_groups():
    """A user of a shared session build joins its group, whatever its module; any other test its module's."""
    assert xdist_group("test_report_traces", ["example_study_page", "tmp_path"], {}) == "malibu_report"
    assert xdist_group("test_validation", ["synth"], {}) == "synth"
    assert xdist_group("test_workflow", ["tmp_path"], {}) == "test_workflow"
