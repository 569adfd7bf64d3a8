"""Frozen dataclasses for every persisted row; importing this registers them all."""

from emtp_bench.records import episode, grades, kb, release, scene, scoring, task  # noqa: F401
