"""The import layering of docs/ARCHITECTURE: scoring needs none of the mining code, the
simulator knows nothing of language or ALFRED, and the core never imports the agents."""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "emtp_bench"


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


@cache
def direct_imports(name: str) -> frozenset[str]:
    """Every module ``name`` imports, at any depth of its code (function bodies too).

    The root package is the exception: every ``emtp_bench.x`` import runs its
    ``__init__``, whose functions (``load``, ``make_env``) are facades that import their
    implementation only when called, so only its module-level imports count.
    """
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    nodes = tree.body if name == "emtp_bench" else list(ast.walk(tree))
    found = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return frozenset(found)


def closure(prefix: str) -> set[str]:
    """Project modules reachable by imports from the modules under ``prefix``."""
    todo = [m for m in MODULES if m == prefix or m.startswith(prefix + ".")]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        for imported in direct_imports(name):
            parts = imported.split(".")
            for k in range(len(parts), 0, -1):
                candidate = ".".join(parts[:k])
                if candidate in MODULES:
                    todo.append(candidate)
                    break
    return seen


def under(modules: set[str], *prefixes: str) -> list[str]:
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in prefixes))


def test_scoring_never_reaches_the_miner_the_reader_or_the_pipeline():
    reached = closure("emtp_bench.scoring")
    assert under(reached, "emtp_bench.kb", "emtp_bench.alfred", "emtp_bench.pipeline") == []
    assert "emtp_bench.sim.transition" in reached  # the scorer does replay


def test_simulator_knows_nothing_of_language_or_alfred():
    reached = closure("emtp_bench.sim")
    banned = under(
        reached, "emtp_bench.alfred", "emtp_bench.kb", "emtp_bench.tasks", "emtp_bench.nlp"
    )
    assert banned == []


def test_core_never_imports_reference_agents():
    for name in MODULES:
        for imported in direct_imports(name):
            assert not imported.startswith("reference_agents"), name


def test_the_closure_follows_function_level_imports():
    # emtp_bench.environment imports the split reader inside make_env
    assert "emtp_bench.scoring.split" in closure("emtp_bench.environment")


def test_the_environment_and_its_subgoal_variant_import_one_way():
    assert "emtp_bench.sim.env" in closure("emtp_bench.sim.subgoal")
    assert "emtp_bench.sim.subgoal" not in closure("emtp_bench.sim.env")
