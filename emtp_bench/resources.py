"""Files that ship with the package: the recipes, the JSON Schemas and the split files.

In a source checkout they are the top-level ``recipes/``, ``schemas/`` and ``splits/``. A
wheel carries copies as ``emtp_bench/_data/<name>/``, put there at build time by the build
hook in ``setup.py`` (docs/release.md, Packaging), so an installed package builds from any
directory. :func:`data_dir` finds whichever is present, the wheel's copy first.
"""

from __future__ import annotations

from pathlib import Path

DATA_DIRS = ("recipes", "schemas", "splits")
PACKAGE_DIR = Path(__file__).resolve().parent
CHECKOUT_DIR = PACKAGE_DIR.parent


def data_dir(name: str) -> Path:
    """The directory of shipped files ``name`` (one of :data:`DATA_DIRS`)."""
    if name not in DATA_DIRS:
        raise ValueError(f"unknown data directory {name!r}; expected one of {DATA_DIRS}")
    shipped = PACKAGE_DIR / "_data" / name
    return shipped if shipped.is_dir() else CHECKOUT_DIR / name


def recipe_names() -> list[str]:
    """Names of the shipped recipes (``default``, ``paper``, ``tiny``)."""
    return sorted(p.stem for p in data_dir("recipes").glob("*.yaml"))


def shipped_file(relative: str | Path) -> Path:
    """A path such as ``splits/ai2thor.json`` among the shipped files."""
    parts = Path(relative).parts
    if not parts or parts[0] not in DATA_DIRS:
        raise ValueError(f"{relative}: not under one of {DATA_DIRS}")
    return data_dir(parts[0]).joinpath(*parts[1:])
