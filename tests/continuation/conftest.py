"""Fixtures of the continuation tests: the scipy stand-in integrator, for the tests that need
an integrator independent of the compiled one (a problem takes it as its flow:
``problem.with_flow(standin_flow)``)."""

from __future__ import annotations

import pytest


@pytest.fixture
def standin_flow():
    """The scipy stand-in flow kernel (tests/continuation/flow_standin.py)."""
    from .flow_standin import flow

    return flow
