"""Shared fixtures: the built-in plans are computed once per session."""

from __future__ import annotations

import os
from importlib import resources

import pytest
from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")

# CI replays the same examples every run (a failure there is then reproducible); locally
# hypothesis explores new ones.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

import ballast  # noqa: E402

PAPER_TOML = resources.files("ballast.scenario").joinpath("builtin",
    "paper.toml").read_text(encoding="utf-8")


@pytest.fixture(scope="session")
def paper_plan():
    return ballast.plan(ballast.load_scenario("paper"))


@pytest.fixture(scope="session")
def emergency_plan():
    return ballast.plan(ballast.load_scenario("emergency-stop"))


@pytest.fixture()
def paper_toml() -> str:
    """The text of the paper scenario, to edit into variants."""
    return PAPER_TOML
