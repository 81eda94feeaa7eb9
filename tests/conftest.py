"""Shared fixtures: runs are cached per session so that several tests can look at one run."""

from __future__ import annotations

import functools

import pytest

from walkopt.config import Params
from walkopt.runner import run_scenario
from walkopt.simulation.closed_loop import SimulationResult


@functools.cache
def cached_run(scenario: str, mode: str) -> SimulationResult:
    return run_scenario(Params(), scenario, mode)


@pytest.fixture(scope="session")
def params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def walk_adaptive() -> SimulationResult:
    return cached_run("walk", "adaptive")


@pytest.fixture(scope="session")
def lateral_adaptive() -> SimulationResult:
    return cached_run("lateral-push", "adaptive")
