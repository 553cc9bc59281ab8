"""Test-wide set-up: compiled libraries go to one temporary cache per test session."""
import os
import tempfile

import pytest

_CACHE = tempfile.mkdtemp(prefix="motplan-test-cache-")
os.environ.setdefault("MOTPLAN_CACHE", _CACHE)


@pytest.fixture(scope="session")
def paper_problem():
    from symbolic.problem import TrajectoryProblem
    from symbolic.task import paper_task
    return TrajectoryProblem(paper_task())
