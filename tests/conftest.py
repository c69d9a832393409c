"""Every test composes configs with the typed schema registered (scripts import it too)."""

import pytest
import torch

import driving.training.schema  # noqa: F401


@pytest.fixture(autouse=True)
def _denormals_as_the_process_started():
    """A Workspace flushes denormals for its process (train.flush_denormal); a later test in
    the same process (hypothesis refuses to run without subnormal floats) must not inherit it."""
    yield
    torch.set_flush_denormal(False)
