"""The ``scores.json`` document a score report writes (``schemas/scores.schema.json``).

:data:`FIGURES` names every averaged per-episode figure with its meaning; the scorer
computes exactly these (``tests/test_compare.py`` checks), and the JSON Schema below is
built from them, so the schema and the report cannot drift apart.
"""

from __future__ import annotations

from typing import Any

BUDGET_LABELS = ("1.5L", "2L", "3L")  # emtp_bench.scoring.metrics.BUDGETS as labels

FIGURES: dict[str, str] = {
    "SR": "success rate: mean of R (strict goal held within max_steps)",
    "SPL": "mean of R * L / max(L, D), L and D in joint steps",
    "graded_SR": "mean graded credit: R times the grade of the receptacle used over the answer's",
    "graded_SPL": "mean of graded credit * L / max(L, D)",
    "lenient_SR": "success rate of the lenient goal (any KB-listed receptacle)",
}
for _b in BUDGET_LABELS:
    FIGURES[f"SR@{_b}"] = f"success within {_b[:-1]} times L joint steps"
    FIGURES[f"SPL@{_b}"] = f"SPL of the episodes that succeeded within {_b[:-1]} L"

_INTERVAL = {
    "anyOf": [
        {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 2,
            "maxItems": 2,
            "description": "95% percentile interval, bootstrap clustered by task (seeded)",
        },
        {"type": "null", "description": "fewer than two tasks: no interval"},
    ]
}

GROUP_SCHEMA: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "required": [
        "episodes",
        "tasks",
        *FIGURES,
        "total_actions",
        "mean_balance",
        "missing",
        "ci95",
    ],
    "properties": {
        "episodes": {"type": "integer", "minimum": 0, "description": "episodes in the group"},
        "tasks": {"type": "integer", "minimum": 0, "description": "distinct tasks (clusters)"},
        **{
            name: {"type": "number", "minimum": 0, "maximum": 1, "description": doc}
            for name, doc in FIGURES.items()
        },
        "total_actions": {
            "type": "integer",
            "minimum": 0,
            "description": "agent actions other than Wait and Stop, summed",
        },
        "mean_balance": {
            "type": "number",
            "minimum": 0,
            "maximum": 1,
            "description": "mean over episodes of least over most active agent's actions",
        },
        "missing": {"type": "integer", "minimum": 0, "description": "episodes not submitted"},
        "ci95": {
            "type": "object",
            "additionalProperties": False,
            "required": list(FIGURES),
            "properties": {name: _INTERVAL for name in FIGURES},
        },
    },
}

_BREAKDOWN = {"type": "object", "additionalProperties": {"$ref": "#/$defs/group"}}
_SHA = {"type": "string", "pattern": "^[0-9a-f]{64}$"}

SCORES_JSON_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://emtp-bench.dev/schemas/scores.schema.json",
    "title": "scores",
    "description": "A score report (scores.json): figures overall and per cell, with intervals.",
    "type": "object",
    "additionalProperties": False,
    "required": [
        "overall",
        "by_setting",
        "by_task_type",
        "by_mask_level",
        "by_setting_and_type",
        "missing_episodes",
        "provenance",
    ],
    "$defs": {"group": GROUP_SCHEMA},
    "properties": {
        "overall": {"$ref": "#/$defs/group"},
        "by_setting": {**_BREAKDOWN, "description": "easy, hard"},
        "by_task_type": {**_BREAKDOWN, "description": "I, II, III, IV"},
        "by_mask_level": {**_BREAKDOWN, "description": "0 to 3"},
        "by_setting_and_type": {**_BREAKDOWN, "description": "cells '<setting>/<type>'"},
        "missing_episodes": {"type": "array", "items": {"type": "string"}},
        "provenance": {
            "type": "object",
            "additionalProperties": False,
            "description": "what was scored, by content (no path as typed)",
            "required": [
                "split_name",
                "split_manifest_sha256",
                "episodes_sha256",
                "submission_sha256",
                "versions",
            ],
            "properties": {
                "split_name": {
                    "type": "string",
                    "description": "the name of the split directory scored (e.g. test_unseen)",
                },
                "split_manifest_sha256": {"anyOf": [_SHA, {"type": "null"}]},
                "episodes_sha256": _SHA,
                "answers_sha256": {
                    **_SHA,
                    "description": "the private answer key, when a public split was scored",
                },
                "submission_sha256": _SHA,
                "versions": {"type": "object", "additionalProperties": {"type": "string"}},
            },
        },
    },
}
