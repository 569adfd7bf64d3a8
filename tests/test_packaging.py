"""Packaging: shipped recipes, schemas and split files; recipe names; the wheel.

``test_wheel_installs_and_builds_from_an_empty_directory`` (marker ``wheel``, about a
minute) builds the sdist and, from it, the wheel with ``python -m build``, installs the
wheel into a fresh virtual environment and runs the README's main command there from an
empty directory. Two things differ from a user's machine, to keep it fast and offline:
the wheel is installed with ``--no-deps`` and the fresh environment reads the already
installed dependencies through a path file (never this checkout, whose ``emtp_bench``
would otherwise shadow the wheel's), and the command builds the ``tiny`` recipe instead of
``default`` (the same code path; CI builds ``default`` from the README's command).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest
import yaml

from emtp_bench.errors import InputError
from emtp_bench.pipeline.recipe import load_recipe, resolve_recipe
from emtp_bench.resources import DATA_DIRS, data_dir, recipe_names
from emtp_bench.schema import check_schemas

REPO = Path(__file__).resolve().parents[1]
IGNORED = shutil.ignore_patterns(
    ".git", "out", "build", "dist", "__pycache__", "*.egg-info", ".pytest_cache", ".ruff_cache"
)


def readme_main_command() -> str:
    """The line after the README's ``<!-- main-command -->`` marker's code fence."""
    lines = (REPO / "README.md").read_text(encoding="utf-8").splitlines()
    at = lines.index("<!-- main-command -->")
    assert lines[at + 1].startswith("```")
    return lines[at + 2]


def test_shipped_directories_are_the_checkout_ones():
    for name in DATA_DIRS:
        assert data_dir(name) == REPO / name
    check_schemas(data_dir("schemas"))


def test_recipe_names_resolve_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert recipe_names() == ["default", "million", "paper", "tiny"]
    for name in recipe_names():
        recipe = load_recipe(name)
        assert recipe.name == name
        assert resolve_recipe(f"{name}.yaml") == REPO / "recipes" / f"{name}.yaml"


def test_an_existing_file_wins_over_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    body = yaml.safe_load((REPO / "recipes" / "tiny.yaml").read_text())
    body["name"] = "mine"
    Path("tiny").write_text(yaml.safe_dump(body))
    assert load_recipe("tiny").name == "mine"


def test_an_unknown_recipe_name_suggests_the_closest(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(
        InputError, match=r"shipped recipe \(default, million, paper, tiny\); did you mean 'tiny'"
    ):
        load_recipe("tiyn")


def test_readme_main_command_builds_a_shipped_recipe_by_name():
    command = readme_main_command()
    assert re.fullmatch(r"pip install \. && emtp-bench build --recipe default", command)


def test_package_is_typed_and_licensed():
    assert (REPO / "emtp_bench" / "py.typed").is_file()
    assert "MIT License" in (REPO / "LICENSE").read_text()
    assert "## 0.1.0" in (REPO / "CHANGELOG.md").read_text()


def _fresh_venv(root: Path) -> Path:
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = Path(
        subprocess.run(
            [
                str(venv / "bin" / "python"),
                "-c",
                "import sysconfig; print(sysconfig.get_path('purelib'))",
            ],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
    )
    # the dependencies already installed here, after the venv's own site-packages
    deps = {sysconfig.get_path("purelib"), sysconfig.get_path("platlib")}
    (site / "zz_test_dependencies.pth").write_text("\n".join(sorted(deps)) + "\n")
    return venv


@pytest.mark.wheel
def test_wheel_installs_and_builds_from_an_empty_directory(tmp_path):
    source = Path(shutil.copytree(REPO, tmp_path / "src", ignore=IGNORED))
    dist = tmp_path / "dist"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    subprocess.run(
        [sys.executable, "-m", "build", "--no-isolation", "--outdir", str(dist), str(source)],
        check=True,
        capture_output=True,
        env=env,
    )
    (wheel,) = dist.glob("emtp_bench-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for shipped in (
        "emtp_bench/_data/recipes/default.yaml",
        "emtp_bench/_data/recipes/paper.yaml",
        "emtp_bench/_data/recipes/tiny.yaml",
        "emtp_bench/_data/schemas/scores.schema.json",
        "emtp_bench/_data/splits/ai2thor.json",
        "emtp_bench/py.typed",
        "emtp_bench/kb/bundled/triples.parquet",
    ):
        assert shipped in names, shipped
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)

    venv = _fresh_venv(tmp_path)
    python = venv / "bin" / "python"
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
         "--no-index", str(wheel)],
        check=True,
        env=env,
    )  # fmt: skip
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env['PATH']}"
    empty = tmp_path / "empty"
    empty.mkdir()
    where = subprocess.run(
        [str(python), "-c", "import emtp_bench; print(emtp_bench.__file__)"],
        check=True, capture_output=True, text=True, cwd=empty, env=env,
    ).stdout  # fmt: skip
    assert where.startswith(str(venv)), where
    command = readme_main_command().split("&&")[1].strip().replace("default", "tiny")
    run = subprocess.run(
        [*command.split(), "--quiet"], cwd=empty, env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    assert (empty / "out" / "tiny" / "manifest.json").is_file()
    assert (empty / "out" / "tiny" / "README.md").is_file()
    checked = subprocess.run(
        ["emtp-bench", "validate", "out/tiny"], cwd=empty, env=env, capture_output=True, text=True
    )
    assert checked.returncode == 0, checked.stderr
    shipped_schemas = subprocess.run(
        [str(python), "-c", "from emtp_bench.resources import data_dir; "
         "from emtp_bench.schema import check_schemas; check_schemas(data_dir('schemas'))"],
        cwd=empty, env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert shipped_schemas.returncode == 0, shipped_schemas.stderr
