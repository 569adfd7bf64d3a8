"""The submission format and its validation.

A submission is JSONL, one episode per line (schema: ``schemas/submission.schema.json``)::

    {"episode_id": "...", "actions": [["MoveAhead", "RotateLeft", "Wait"], ...],
     "predicted_receptacles": [...], "allocation": [...]}

``actions`` holds one joint action per step: one entry per agent, an action string
(``"PickupObject Apple|+00.36|+01.16|+00.25"``) or ``null`` once that agent has stopped.
The optional diagnostics are kept but never scored. Validation reads the file as a stream
(one line in memory at a time) and reports every problem with its line number; only a
submission without problems is replayed.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from emtp_bench.errors import EmtpError
from emtp_bench.records.documents import SUBMISSION_JSON_SCHEMA  # noqa: F401  (its home)
from emtp_bench.sim.actions import STOP, Action, MalformedActionError, parse_action

MAX_LINE_BYTES = 1 << 20  # 1 MiB per episode line
MAX_PROBLEMS_SHOWN = 50
ALLOWED_KEYS = frozenset({"episode_id", "actions", "predicted_receptacles", "allocation"})
OnValid = Callable[[str, list[tuple[Action | None, ...]]], None]


class SubmissionError(EmtpError):
    """A submission with problems; ``problems`` lists every one found."""

    def __init__(self, path: Path, problems: list[str]):
        self.problems = problems
        shown = problems[:MAX_PROBLEMS_SHOWN]
        more = len(problems) - len(shown)
        text = f"{path}: {len(problems)} problem(s) in the submission:\n  " + "\n  ".join(shown)
        if more > 0:
            text += f"\n  ... and {more} more"
        super().__init__(text)


@dataclass
class ValidatedSubmission:
    """Where each submitted episode's line starts (byte offset) and its line number."""

    path: Path
    offsets: dict[str, tuple[int, int]] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a valid JSON number")


def _lines(handle: BinaryIO) -> Iterator[tuple[int, int, bytes | None]]:
    """(line number, byte offset, content or None if longer than MAX_LINE_BYTES)."""
    number = 0
    offset = 0
    while True:
        start = offset
        chunk = handle.readline(MAX_LINE_BYTES + 1)
        if not chunk:
            return
        number += 1
        offset += len(chunk)
        if len(chunk) > MAX_LINE_BYTES and not chunk.endswith(b"\n"):
            while chunk and not chunk.endswith(b"\n"):
                chunk = handle.readline(MAX_LINE_BYTES)
                offset += len(chunk)
            yield number, start, None
            continue
        yield number, start, chunk


def decode_line(raw: bytes) -> Any:
    """JSON of one line (UTF-8, no NaN/Infinity); raises ValueError with the reason."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"not UTF-8 ({exc.reason} at byte {exc.start})") from None
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not valid JSON ({exc.msg} at column {exc.colno})") from None
    except RecursionError:
        raise ValueError("not valid JSON (nested too deeply)") from None


def parse_actions(
    body: dict, world, n_agents: int, max_steps: int
) -> tuple[list[tuple[Action | None, ...]], list[str]]:
    """Parse and structurally check ``body["actions"]``; return joint actions and problems."""
    problems: list[str] = []
    steps = body["actions"]
    if len(steps) > max_steps:
        problems.append(f"{len(steps)} joint steps, more than the episode's max_steps {max_steps}")
        return [], problems
    stopped = [False] * n_agents
    anyone_stopped = False
    joint_actions = []
    cache: dict[str, Action] = world.parsed_actions
    joints: dict[tuple, tuple[Action, ...]] = world.parsed_joints
    if len(cache) > 100_000:
        cache.clear()
    if len(joints) > 100_000:
        joints.clear()
    for t, joint in enumerate(steps):
        if not isinstance(joint, list) or len(joint) != n_agents:
            problems.append(f"step {t}: expected a list of {n_agents} actions (one per agent)")
            return [], problems
        if not anyone_stopped:  # a joint action seen before, with no null and no Stop
            try:
                known = joints.get(tuple(joint))
            except TypeError:  # an unhashable entry: the checks below name it
                known = None
            if known is not None:
                joint_actions.append(known)
                continue
        parsed: list[Action | None] = []
        for agent, text in enumerate(joint):
            if text is None:
                if not stopped[agent]:
                    problems.append(f"step {t}, agent {agent}: null before the agent sent Stop")
                    return [], problems
                parsed.append(None)
                continue
            if stopped[agent]:
                problems.append(f"step {t}, agent {agent}: an action after Stop (use null)")
                return [], problems
            action = cache.get(text) if isinstance(text, str) else None
            if action is None:
                try:
                    action = parse_action(text, world.object_index)
                except MalformedActionError as exc:
                    problems.append(f"step {t}, agent {agent}: {exc}")
                    return [], problems
                cache[text] = action
            if action.code == STOP:
                stopped[agent] = True
            parsed.append(action)
        row = tuple(parsed)
        if not anyone_stopped:
            anyone_stopped = any(stopped)
            if not anyone_stopped:
                joints[tuple(joint)] = row
        joint_actions.append(row)
    return joint_actions, problems


def _strings_or_nulls(value: Any, n_agents: int) -> bool:
    return (
        isinstance(value, list)
        and len(value) == n_agents
        and all(v is None or isinstance(v, str) for v in value)
    )


def _check_diagnostics(body: dict, n_agents: int) -> list[str]:
    """The optional diagnostics as ``schemas/submission.schema.json`` defines them: per
    step, ``predicted_receptacles`` a string, null or one string/null per agent;
    ``allocation`` one string/null per agent. Only the first bad step of each is named."""
    problems = []
    per_agent = f"a list of {n_agents} strings/nulls (one per agent)"
    for key, item_ok, expected in (
        (
            "predicted_receptacles",
            lambda v: v is None or isinstance(v, str) or _strings_or_nulls(v, n_agents),
            f"a string, null or {per_agent}",
        ),
        ("allocation", lambda v: _strings_or_nulls(v, n_agents), per_agent),
    ):
        if key not in body:
            continue
        value = body[key]
        if not isinstance(value, list):
            problems.append(f"'{key}' must be a list (per step), got {type(value).__name__}")
            continue
        bad = next((t for t, item in enumerate(value) if not item_ok(item)), None)
        if bad is not None:
            problems.append(f"'{key}'[{bad}]: expected {expected}, got {value[bad]!r:.60}")
    return problems


def validate(path: Path, split, on_valid: OnValid | None = None) -> ValidatedSubmission:
    """Check every line of the submission at ``path`` against ``split`` (a SplitData).

    ``on_valid(episode_id, joint_actions)`` is called with the parsed actions of each line
    without problems, as it is read, so a scorer can replay a line parsed only once."""
    path = Path(path)
    result = ValidatedSubmission(path)
    if not path.is_file():
        raise EmtpError(f"{path}: no submission file there")
    with open(path, "rb") as handle:
        for number, offset, raw in _lines(handle):
            where = f"line {number}"
            if raw is None:
                result.problems.append(f"{where}: longer than {MAX_LINE_BYTES} bytes")
                continue
            if not raw.strip():
                continue
            try:
                body = decode_line(raw)
            except ValueError as exc:
                result.problems.append(f"{where}: {exc}")
                continue
            if not isinstance(body, dict):
                result.problems.append(f"{where}: expected a JSON object")
                continue
            extra = sorted(set(body) - ALLOWED_KEYS)
            if extra:
                result.problems.append(
                    f"{where}: unknown key(s) {', '.join(repr(k) for k in extra)}; "
                    f"allowed: {', '.join(sorted(ALLOWED_KEYS))} "
                    "(outcomes are never taken from a submission)"
                )
                continue
            episode_id = body.get("episode_id")
            if not isinstance(episode_id, str):
                result.problems.append(f"{where}: 'episode_id' must be a string")
                continue
            where = f"line {number} (episode {episode_id})"
            info = split.episodes.get(episode_id)
            if info is None:
                from emtp_bench.errors import UnknownNameError

                result.problems.append(
                    f"{where}: {UnknownNameError('episode id', episode_id, split.episodes)}"
                )
                continue
            if episode_id in result.offsets:
                result.problems.append(
                    f"{where}: repeats the episode of line {result.offsets[episode_id][1]}"
                )
                continue
            if not isinstance(body.get("actions"), list):
                result.problems.append(f"{where}: 'actions' must be a list of joint actions")
                continue
            problems = _check_diagnostics(body, info.n_agents)
            joint_actions, action_problems = parse_actions(
                body, split.world_of(info), info.n_agents, info.submission_max_steps
            )
            problems.extend(action_problems)
            if problems:
                result.problems.extend(f"{where}: {p}" for p in problems)
                continue
            result.offsets[episode_id] = (offset, number)
            if on_valid is not None:
                on_valid(episode_id, joint_actions)
    return result


def read_episode_line(path: Path, offset: int) -> dict:
    """Re-read one validated line."""
    with open(path, "rb") as handle:
        handle.seek(offset)
        return decode_line(handle.readline(MAX_LINE_BYTES + 1))
