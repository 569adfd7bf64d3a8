"""The submission format and its validation.

A submission is JSONL, one episode per line (schema: ``schemas/submission.schema.json``)::

    {"episode_id": "...", "actions": [["MoveAhead", "RotateLeft", "Wait"], ...],
     "predicted_receptacles": [...], "allocation": [...]}

``actions`` holds one joint action per step: one entry per agent, an action string
(``"PickupObject Apple|+00.36|+01.16|+00.25"``) or ``null`` once that agent has stopped.
The optional diagnostics are kept but never scored. Validation reads the file as a stream
(one line in memory at a time) and reports every problem with its line number; only a
submission without problems is replayed.

Each action has one spelling: the name, then for interactions one ASCII space and the
object id (``Action.text``). Any other whitespace (double or no-break spaces, a trailing
blank) is a problem naming the episode, step and agent, never silently accepted. Unknown
episode ids are reported as one grouped problem when there are several, with the split
they belong to when it is a sibling split of the one scored.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from emtp_bench.errors import EmtpError, UnknownNameError
from emtp_bench.records.documents import SUBMISSION_JSON_SCHEMA  # noqa: F401  (its home)
from emtp_bench.sim.actions import STOP, Action, MalformedActionError, parse_action

MAX_LINE_BYTES = 1 << 20  # 1 MiB per episode line
MAX_PROBLEMS_SHOWN = 50
UNKNOWN_IDS_SHOWN = 3  # examples quoted in the grouped "unknown episode ids" problem
ALLOWED_KEYS = frozenset({"episode_id", "actions", "predicted_receptacles", "allocation"})
OnValid = Callable[[str, list[tuple[Action | None, ...]]], None]


class SubmissionError(EmtpError):
    """A submission with problems; ``problems`` lists every one found."""

    def __init__(self, path: Path, problems: list[str]):
        self.problems = problems
        if len(problems) == 1:
            super().__init__(f"{path}: 1 problem in the submission: {problems[0]}")
            return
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


def _parse_one(text: object, world, removed: frozenset[str]) -> Action:
    """One action in its canonical spelling; raise :class:`MalformedActionError`."""
    if not isinstance(text, str):
        return parse_action(text, world.object_index)
    normal = " ".join(text.split())  # every run of (Unicode) whitespace as one space
    if normal.partition(" ")[2] in removed:
        raise MalformedActionError(
            f"object '{normal.partition(' ')[2]}' was removed from this episode by masking"
        )
    action = parse_action(normal, world.object_index)
    if text != normal:
        raise MalformedActionError(
            f"{text!r} is not the action's spelling; write {action.text(world.object_ids)!r} "
            "(the name, then one space and the object id for interactions, no other whitespace)"
        )
    return action


def parse_actions(
    body: dict, world, n_agents: int, max_steps: int, removed: frozenset[str] = frozenset()
) -> tuple[list[tuple[Action | None, ...]], list[str]]:
    """Parse and structurally check ``body["actions"]``; return joint actions and problems.

    ``removed`` holds the object ids that the episode's masking took out of ``world``."""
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
                    action = _parse_one(text, world, removed)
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
    unknown: list[tuple[int, str]] = []  # (line, episode id) not in the split
    unknown_at = 0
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
                if not unknown:
                    unknown_at = len(result.problems)
                unknown.append((number, episode_id))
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
                body,
                split.world_of(info),
                info.n_agents,
                info.submission_max_steps,
                info.removed_objects,
            )
            problems.extend(action_problems)
            if problems:
                result.problems.extend(f"{where}: {p}" for p in problems)
                continue
            result.offsets[episode_id] = (offset, number)
            if on_valid is not None:
                on_valid(episode_id, joint_actions)
    if unknown:
        result.problems.insert(unknown_at, unknown_ids_problem(unknown, split))
    return result


def unknown_ids_problem(unknown: list[tuple[int, str]], split) -> str:
    """One problem for every unknown episode id: the count, examples, and the sibling split
    that holds them (or the closest known id, for a single typo)."""
    if len(unknown) == 1:
        number, episode_id = unknown[0]
        error = UnknownNameError("episode id", episode_id, split.episodes)
        return f"line {number} (episode {episode_id}): {error}"
    ids = [episode_id for _, episode_id in unknown]
    lines = [number for number, _ in unknown]
    examples = ", ".join(repr(e) for e in ids[:UNKNOWN_IDS_SHOWN])
    text = f"{len(ids)} unknown episode ids (lines {lines[0]}-{lines[-1]}), e.g. {examples}"
    owner, held = _sibling_holding(split.path, set(ids))
    if owner is not None:
        text += f"; {held} of them are episodes of {owner}: did you mean --split {owner}?"
    return text


def _sibling_holding(split_dir: Path, ids: set[str]) -> tuple[Path | None, int]:
    """The sibling split directory holding most of ``ids``, and how many it holds."""
    from emtp_bench.io.parquet import read_table, table_exists

    best: tuple[Path | None, int] = (None, 0)
    parent = Path(split_dir).parent
    if not parent.is_dir():
        return best
    for candidate in sorted(parent.iterdir()):
        episodes = candidate / "episodes.parquet"
        if candidate.resolve() == Path(split_dir).resolve() or not table_exists(episodes):
            continue
        try:
            known = set(read_table(episodes, columns=["episode_id"]).column(0).to_pylist())
        except EmtpError:
            continue
        held = len(ids & known)
        if held > best[1]:
            best = (candidate, held)
    return best


def read_episode_line(path: Path, offset: int) -> dict:
    """Re-read one validated line."""
    with open(path, "rb") as handle:
        handle.seek(offset)
        return decode_line(handle.readline(MAX_LINE_BYTES + 1))
