"""Build hook: the wheel carries the top-level ``recipes/``, ``schemas/`` and ``splits/`` as
``emtp_bench/_data/<name>/`` (copied at build time, never duplicated in the source tree), so
an installed package resolves ``--recipe default|paper|tiny`` and its split files from any
directory. Everything else is configured in pyproject.toml; docs/release.md, Packaging.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
DATA_DIRS = ("recipes", "schemas", "splits")  # emtp_bench.resources.DATA_DIRS


class BuildPyWithData(build_py):
    """``build_py`` that also copies the shipped data directories into the package."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return  # an editable install reads them from the checkout
        target = Path(self.build_lib) / "emtp_bench" / "_data"
        for name in DATA_DIRS:
            source = ROOT / name
            if not source.is_dir():
                raise FileNotFoundError(f"{source}: missing from the source tree (MANIFEST.in)")
            shutil.rmtree(target / name, ignore_errors=True)
            shutil.copytree(source, target / name)

    def get_outputs(self, include_bytecode: bool = True) -> list[str]:
        target = Path(self.build_lib) / "emtp_bench" / "_data"
        copied = [
            target / name / path.relative_to(ROOT / name)
            for name in DATA_DIRS
            for path in sorted((ROOT / name).rglob("*"))
            if path.is_file()
        ]
        return super().get_outputs(include_bytecode) + [str(p) for p in copied]


setup(cmdclass={"build_py": BuildPyWithData})
