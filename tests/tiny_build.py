"""Builds of ``recipes/tiny.yaml`` shared by test_episodes.py and test_build.py.

A build takes a few seconds; each distinct ``key`` is built once per test session into
pytest's temporary directory. Tests must not modify a shared build: copy it first.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from emtp_bench.pipeline.build import BuildReport, build
from emtp_bench.pipeline.recipe import load_recipe

REPO = Path(__file__).resolve().parents[1]
TINY = REPO / "recipes" / "tiny.yaml"
SPLITS = ("train", "valid_unseen", "test_unseen")

_BUILDS: dict[str, tuple[Path, BuildReport]] = {}


def tiny_build(
    factory: pytest.TempPathFactory, key: str = "main", workers: int = 1
) -> tuple[Path, BuildReport]:
    """(OUT/tiny, report) of a build of recipes/tiny.yaml, built once per ``key``."""
    if key not in _BUILDS:
        out = factory.mktemp(f"tiny-{key}")
        report = build(load_recipe(TINY), out, workers=workers)
        _BUILDS[key] = (out / "tiny", report)
    return _BUILDS[key]


def tree_digest(root: Path) -> dict[str, str]:
    """sha256 of every file under ``root``, by relative path."""
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(Path(root).rglob("*"))
        if p.is_file()
    }


_RECIPE_BUILDS: dict[str, tuple[Path, BuildReport]] = {}


def recipe_build(factory: pytest.TempPathFactory, name: str) -> tuple[Path, BuildReport]:
    """(OUT/<name>, report) of a build of recipes/<name>.yaml (two workers), built once
    per test session; ``tiny_build`` is the cheap one most tests use."""
    if name not in _RECIPE_BUILDS:
        out = factory.mktemp(f"recipe-{name}")
        report = build(load_recipe(REPO / "recipes" / f"{name}.yaml"), out, workers=2)
        _RECIPE_BUILDS[name] = (out / name, report)
    return _RECIPE_BUILDS[name]
