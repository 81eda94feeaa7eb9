"""Shared fixtures: runs are cached per session so that several tests can look at one run."""

from __future__ import annotations

import functools

import pytest

from walkopt.analysis.scenario_run import run_scenario
from walkopt.config import Params
from walkopt.simulation.closed_loop import SimulationResult


@functools.cache
def _run(scenario: str, mode: str) -> SimulationResult:
    return run_scenario(Params(), scenario, mode)


@pytest.fixture(scope="session")
def cached_run():
    """``cached_run(scenario, mode)``: the run with the default parameters, made once per session."""
    return _run


@pytest.fixture(scope="session")
def params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def walk_adaptive() -> SimulationResult:
    return _run("walk", "adaptive")


@pytest.fixture(scope="session")
def lateral_adaptive() -> SimulationResult:
    return _run("lateral-push", "adaptive")
