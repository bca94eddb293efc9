"""Shared helpers: short-horizon configs so that episodes end quickly."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

import waymaker


def short_config(preset: str, horizon: int) -> str:
    """The preset's TOML with the task's episode cut at ``horizon`` env steps."""
    text = waymaker.preset_text(preset)
    assert "\n[task]\n" in text, preset
    return text.replace("\n[task]\n", f"\n[task]\nhorizon = {horizon}\n", 1)


@pytest.fixture
def short_pusher() -> str:
    return short_config("pusher-4obs-mp-sac", 40)


EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load_example(name: str):
    """The module of ``python/examples/<name>.py``."""
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
