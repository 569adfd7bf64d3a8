"""The Python examples of README.md and docs/*.md run as written.

Each ```python block runs in a fresh namespace, in a directory where ``out/default`` is a
tiny build and ``release/default`` its release (the examples name the default build's
paths). Lines that only show a result
(comments) are left as they are.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from click.testing import CliRunner
from tiny_build import tiny_build

from emtp_bench.cli.main import cli

REPO = Path(__file__).resolve().parents[1]
# docs/environment.md has its own test, beside the environment's (tests/test_sim_env.py)
OWN_TEST = {"environment.md"}
DOCS = [
    REPO / "README.md",
    *sorted(p for p in (REPO / "docs").glob("*.md") if p.name not in OWN_TEST),
]
BLOCK = re.compile(r"```python\n(.*?)```", re.DOTALL)


def examples() -> list[tuple[str, str]]:
    out = []
    for path in DOCS:
        for n, match in enumerate(BLOCK.finditer(path.read_text(encoding="utf-8"))):
            out.append((f"{path.relative_to(REPO)}#{n}", match.group(1)))
    return out


EXAMPLES = examples()


def test_there_are_examples_to_run():
    assert len(EXAMPLES) >= 4


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    dataset, _ = tiny_build(tmp_path_factory)
    root = tmp_path_factory.mktemp("docs-examples")
    (root / "out").mkdir()
    (root / "out" / "default").symlink_to(dataset, target_is_directory=True)
    args = ["release", "--dataset", str(dataset), "--out", str(root / "release" / "default")]
    result = CliRunner().invoke(cli, [*args, "--answers", str(root / "answers.parquet")])
    assert result.exit_code == 0, result.output  # release/default, as docs/release.md names it
    return root


@pytest.mark.parametrize(("where", "code"), EXAMPLES, ids=[w for w, _ in EXAMPLES])
def test_example_runs(workdir, monkeypatch, where, code):
    monkeypatch.chdir(workdir)
    exec(compile(code, where, "exec"), {"__name__": "__docs__"})  # noqa: S102 - our own docs
