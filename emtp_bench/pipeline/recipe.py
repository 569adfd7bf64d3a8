"""Recipes: versioned, named build configurations (``recipes/*.yaml``).

A recipe is validated against ``schemas/recipe.schema.json`` (unknown keys are rejected
with a "Did you mean ...?"; YAML syntax errors name the line and column; split proportions
must sum to 1), then turned into a :class:`Recipe`. ``recipe_hash`` is the
SHA-256 of the recipe's canonical JSON, recorded in every build's manifest.
"""

from __future__ import annotations

import difflib
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from emtp_bench.errors import InputError
from emtp_bench.records.recipe import RECIPE_JSON_SCHEMA, ROOM_KINDS, SPLIT_NAMES
from emtp_bench.resources import data_dir, recipe_names

__all__ = [
    "RECIPE_JSON_SCHEMA",
    "ROOM_KINDS",
    "SPLIT_NAMES",
    "Recipe",
    "load_recipe",
    "resolve_recipe",
]


@dataclass(frozen=True)
class Recipe:
    name: str
    version: int
    seed: int
    body: dict[str, Any]
    path: str

    @property
    def hash(self) -> str:
        canonical = json.dumps(self.body, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()

    @property
    def uses_alfred(self) -> bool:
        """Whether the build reads an ALFRED checkout (a mined KB or AI2-THOR scenes)."""
        return self.get("kb", "source") == "alfred" or self.get("scenes", "source") == "ai2thor"

    def get(self, *keys: str, default: Any = None) -> Any:
        node: Any = self.body
        for key in keys:
            if not isinstance(node, dict) or key not in node:
                return default
            node = node[key]
        return node


def _schema_at(path: list[Any]) -> dict[str, Any]:
    node = RECIPE_JSON_SCHEMA
    for key in path:
        props = node.get("properties", {})
        if key in props:
            node = props[key]
        else:
            return {}
    return node


_TYPE_NAMES = {
    "integer": "an integer",
    "number": "a number",
    "string": "a string",
    "array": "a list",
    "object": "a mapping",
    "boolean": "true or false",
}
_NAME_RULE = "a name of lower-case letters, digits, '_' and '-' (starting with a letter or digit)"
PROPORTION_TOLERANCE = 1e-6  # how far the split proportions may sum from 1


def _expected(error: jsonschema.ValidationError) -> str:
    """What the schema wanted, in words: 'an integer >= 1', "one of 'a', 'b'"..."""
    schema, value = error.schema, error.validator_value
    kind = _TYPE_NAMES.get(schema.get("type"), "a value")
    if error.validator == "minimum":
        return f"{kind} >= {value}"
    if error.validator == "maximum":
        return f"{kind} <= {value}"
    if error.validator == "type":
        return _TYPE_NAMES.get(value, f"a {value}")
    if error.validator == "enum":
        return "one of " + ", ".join(repr(v) for v in value)
    if error.validator == "pattern":
        return _NAME_RULE
    if error.validator == "minItems":
        return f"a list of at least {value} item(s)"
    if error.validator == "uniqueItems":
        return "a list without repeated items"
    return str(schema.get("description", error.message))


def _explain(error: jsonschema.ValidationError, where: str) -> InputError:
    path = [p for p in error.absolute_path]
    field = ".".join(str(p) for p in path) or None
    if error.validator == "additionalProperties":
        known = list(_schema_at(path).get("properties", {}))
        instance = error.instance if isinstance(error.instance, dict) else {}
        extra = [k for k in instance if k not in known]
        key = extra[0] if extra else "?"
        close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.5)
        hint = f". Did you mean '{close[0]}'?" if close else f"; known keys: {', '.join(known)}"
        full = f"{field}.{key}" if field else str(key)
        return InputError(where, full, "a known recipe key", f"unknown key '{key}'{hint}")
    if error.validator == "required":
        return InputError(where, field, error.message.replace("'", "", 2), "nothing")
    return InputError(where, field, _expected(error), repr(error.instance))


def _yaml_error(path: Path, exc: yaml.YAMLError) -> InputError:
    """The YAML problem with its line and column (1-based), as editors count them."""
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    where = f"{path}: line {mark.line + 1}, column {mark.column + 1}" if mark else str(path)
    return InputError(where, None, f"valid YAML ({problem})")


def resolve_recipe(name_or_path: Path | str) -> Path:
    """The recipe file of a path, or of a shipped recipe's name (``default``, ``paper``,
    ``tiny``: :func:`emtp_bench.resources.recipe_names`); an existing file wins."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    names = recipe_names()
    if path.name == str(name_or_path) and path.stem in names and path.suffix in ("", ".yaml"):
        return data_dir("recipes") / f"{path.stem}.yaml"
    close = difflib.get_close_matches(path.stem, names, n=1, cutoff=0.5)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    raise InputError(
        path, None, f"an existing recipe YAML file or a shipped recipe ({', '.join(names)}){hint}"
    )


def load_recipe(path: Path | str) -> Recipe:
    """Read and validate a recipe (a file, or a shipped recipe's name); every problem
    names the file and the key."""
    path = resolve_recipe(path)
    try:
        body = yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(path, None, "a UTF-8 text file", str(exc)) from None
    except yaml.YAMLError as exc:
        raise _yaml_error(path, exc) from None
    if not isinstance(body, dict):
        raise InputError(path, None, "a mapping of recipe keys")
    validator = jsonschema.Draft202012Validator(RECIPE_JSON_SCHEMA)
    errors = sorted(
        validator.iter_errors(body), key=lambda e: (len(e.absolute_path), str(e.absolute_path))
    )
    if errors:
        raise _explain(errors[0], str(path))
    if body["splits"]["assignment"] == "file" and "file" not in body["splits"]:
        raise InputError(path, "splits.file", "a split file when assignment is 'file'", "nothing")
    if body["splits"]["assignment"] == "proportional" and "proportions" not in body["splits"]:
        raise InputError(
            path, "splits.proportions", "proportions when assignment is 'proportional'", "nothing"
        )
    proportions = body["splits"].get("proportions")
    if body["splits"]["assignment"] == "proportional" and proportions is not None:
        total = sum(proportions.values())
        if abs(total - 1) > PROPORTION_TOLERANCE:
            shown = " + ".join(f"{proportions[s]:g}" for s in SPLIT_NAMES)
            raise InputError(
                path, "splits.proportions", "proportions that sum to 1", f"{shown} = {total:g}"
            )
    if body["scenes"]["source"] == "ai2thor" and body["splits"]["assignment"] != "file":
        raise InputError(
            path, "splits.assignment", "'file' for AI2-THOR floor plans", "proportional"
        )
    return Recipe(body["name"], int(body["version"]), int(body["seed"]), body, str(path))
