"""Shared fixtures: built-in and seeded random stances."""

import numpy as np
import pytest

import poise
from poise import _jit
from poise.testing import random_stance, random_tame_tripod


@pytest.fixture(scope="session", autouse=True)
def _compiled_kernels():
    """The compiled kernels from the first test on (where numba is installed), as a long job
    would have them: a process otherwise starts on the numpy routes (``poise._jit``); the tests of
    that policy run in subprocesses."""
    _jit.load_all()


@pytest.fixture(scope="session")
def paper():
    return poise.scene("paper-experiment")


@pytest.fixture(scope="session")
def tame_tripods():
    rng = np.random.default_rng(20261214)
    return [random_tame_tripod(rng) for _ in range(12)]


@pytest.fixture(scope="session")
def stances():
    rng = np.random.default_rng(7)
    return [random_stance(rng, k) for k in (4, 5, 6, 8)]


def flat(xy, mu=0.5, z=0.0):
    xy = np.asarray(xy, dtype=float)
    return poise.Contacts(np.column_stack([xy, np.full(len(xy), z)]), [[0, 0, 1]] * len(xy), mu)


@pytest.fixture
def numpy_only(monkeypatch):
    """The analytic boundary's numpy route in this test (its compiled kernels reported missing)."""
    from poise.boundary import _kernels

    monkeypatch.setitem(_kernels._STATE, "tried", True)
    monkeypatch.setitem(_kernels._STATE, "kernel", None)
