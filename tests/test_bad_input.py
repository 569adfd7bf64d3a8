"""Bad input through every command of both CLIs (``emtp-bench`` and ``emtp-agents``).

Each row of the table is one command line with one thing wrong. Every one must fail with
exactly one ``Error: ...`` line that names the argument (or file) and what was expected, a
non-zero exit code and no traceback. Ctrl-C during a run with worker processes ends with
"Aborted!", exit code 130 and no process left behind.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import click
import pytest
import yaml
from click.testing import CliRunner
from tiny_build import TINY, tiny_build

from emtp_bench.cli.main import cli as bench_cli
from reference_agents.cli import cli as agents_cli

REPO = Path(__file__).resolve().parents[1]
CLIS = {"emtp-bench": bench_cli, "emtp-agents": agents_cli}


@pytest.fixture(scope="module")
def places(tmp_path_factory) -> dict[str, str]:
    """Paths the table refers to as ``{name}``: a tiny build and bad things to pass."""
    dataset, _ = tiny_build(tmp_path_factory)
    root = tmp_path_factory.mktemp("bad-input")
    afile = root / "afile.txt"
    afile.write_text("not what was expected\n")
    empty = root / "empty"
    empty.mkdir()
    read_only = root / "read-only"
    read_only.mkdir()
    read_only.chmod(0o555)
    if os.access(read_only, os.W_OK):  # the superuser writes anywhere but into /proc
        read_only = Path("/proc")
    body = yaml.safe_load(TINY.read_text())
    recipes = {}
    for name, change in {
        "negative_seed": lambda b: b.update(seed=-2),
        "proportions": lambda b: b["splits"]["proportions"].update(train=0.9),
        "agents": lambda b: b["episodes"].update(agents=7),
    }.items():
        edited = json.loads(json.dumps(body))
        change(edited)
        recipes[name] = root / f"{name}.yaml"
        recipes[name].write_text(yaml.safe_dump(edited, sort_keys=False))
    syntax = root / "syntax.yaml"
    syntax.write_text("name: tiny\nversion: 1\nkb:\n  source: bundled\n  splits: [train\n")
    runs = root / "runs"
    runs.mkdir()
    split = dataset / "test_unseen"
    expert = root / "expert.jsonl"
    result = CliRunner().invoke(bench_cli, ["expert", "--split", str(split), "--out", str(expert)])
    assert result.exit_code == 0, result.output
    other_split = root / "other_split.jsonl"
    shutil.copy(expert, other_split)
    bad_line = root / "bad_line.jsonl"
    bad_line.write_text('{"episode_id": "x", "actions": [}\n')
    return {
        "dataset": str(dataset),
        "split": str(split),
        "episode": json.loads(expert.read_text().splitlines()[0])["episode_id"],
        "valid": str(dataset / "valid_unseen"),
        "scenes": str(dataset / "scenes.parquet"),
        "recipe": str(TINY),
        "file": str(afile),
        "empty": str(empty),
        "missing": str(root / "missing"),
        "read_only": str(read_only),
        "runs": str(runs),
        "expert": str(expert),
        "bad_line": str(bad_line),
        "syntax": str(syntax),
        **{f"recipe_{k}": str(v) for k, v in recipes.items()},
    }


# (CLI, arguments, fragments the error line must hold)
CASES: list[tuple[str, str, tuple[str, ...]]] = [
    # emtp-bench build
    ("emtp-bench", "build --recipe {recipe} --out {file}", ("'--out'", "is a file")),
    ("emtp-bench", "build --recipe {recipe} --out {file}/sub", ("'--out'", "is a file, so")),
    ("emtp-bench", "build --recipe {recipe} --out {read_only}/out", ("{read_only}",)),
    ("emtp-bench", "build --recipe {missing}", ("{missing}", "shipped recipe")),
    ("emtp-bench", "build --recipe {empty}", ("{empty}", "recipe")),
    ("emtp-bench", "build --recipe {recipe} --workers 0", ("'--workers'", "1<=x<=64")),
    ("emtp-bench", "build --recipe {recipe} --workers -3", ("'--workers'", "1<=x<=64")),
    ("emtp-bench", "build --recipe {recipe} --alfred {missing}", ("ALFRED checkout",)),
    ("emtp-bench", "build --recipe {syntax}", ("line 6, column 1", "valid YAML")),
    ("emtp-bench", "build --recipe {recipe_negative_seed}", ("expected an integer >= 0, got -2",)),
    ("emtp-bench", "build --recipe {recipe_proportions}", ("sum to 1", "= 1.56")),
    ("emtp-bench", "build --recipe {recipe_agents}", ("'episodes.agents'", "<= 6, got 7")),
    ("emtp-bench", "build", ("Missing option '--recipe'",)),
    ("emtp-bench", "bild", ("No such command 'bild'",)),
    # validate, audit, expert
    ("emtp-bench", "validate {missing}", ("'DIRECTORY'", "does not exist")),
    ("emtp-bench", "validate {file}", ("'DIRECTORY'", "is a file")),
    ("emtp-bench", "validate {empty}", ("manifest.json",)),
    ("emtp-bench", "audit {missing}", ("'DATASET'", "does not exist")),
    ("emtp-bench", "audit {empty}", ("manifest.json",)),
    ("emtp-bench", "audit {dataset} --answers -1", ("'--answers'", "x>=0")),
    ("emtp-bench", "expert --split {empty} --out {missing}", ("'--split'", "no episodes.parquet")),
    ("emtp-bench", "expert --split {dataset} --out x", ("'--split'", "test_unseen, train")),
    ("emtp-bench", "expert --split {split} --out {empty}", ("'--out'", "is a directory")),
    # score
    ("emtp-bench", "score --split {missing} --submission {expert} --out {missing}", ("'--split'",)),
    ("emtp-bench", "score --split {split} --submission {missing} --out o", ("'--submission'",)),
    ("emtp-bench", "score --split {split} --submission {empty} --out o", ("is a directory",)),
    ("emtp-bench", "score --split {split} --submission {expert} --out {file}", ("'--out'",)),
    ("emtp-bench", "score --split {split} --submission {bad_line} --out o", ("not valid JSON",)),
    # kb
    ("emtp-bench", "kb show haet Bread", ("unknown action 'haet'", "Did you mean 'heat'")),
    ("emtp-bench", "kb show heat Bred", ("unknown AI2-THOR object type 'Bred'",)),
    ("emtp-bench", "kb show heat Bread --kb {missing}", ("'--kb'", "does not exist")),
    ("emtp-bench", "kb show heat Bread --source people", ("'--source'",)),
    ("emtp-bench", "kb show heat Bread --room garage", ("'--room'", "garage")),
    ("emtp-bench", "kb housekeep --housekeep {missing}", ("'--housekeep'", "does not exist")),
    ("emtp-bench", "kb housekeep --housekeep {empty}", ("votes.csv",)),
    ("emtp-bench", "kb coverage --housekeep {file}", ("'--housekeep'", "is a file")),
    # mine
    ("emtp-bench", "mine --alfred {missing} --out {empty}", ("not a directory",)),
    ("emtp-bench", "mine --alfred {empty} --out {file}", ("'--out'", "is a file")),
    ("emtp-bench", "mine --alfred {empty} --out o --workers 0", ("'--workers'",)),
    ("emtp-bench", "mine --alfred {empty} --out o --train-floor-plans {missing}", ("does not",)),
    # paraphrase
    ("emtp-bench", "paraphrase 'Heat the bread' --n -1", ("'--n'", "0<=x<=100")),
    ("emtp-bench", "paraphrase 'Heat the bread' --kb {file}", ("'--kb'", "is a file")),
    ("emtp-bench", "paraphrase 'Heat the bread' --wordnet maybe", ("'--wordnet'",)),
    # render
    ("emtp-bench", "render scene x --scenes {missing}", ("{missing}",)),
    ("emtp-bench", "render scene nope --scenes {scenes} --out {missing}.png", ("nope",)),
    ("emtp-bench", "render scene x --scenes {scenes} --dpi 10", ("'--dpi'",)),
    ("emtp-bench", "render episode x --split {missing}", ("{missing}",)),
    ("emtp-bench", "render episode nope --split {split} --out {missing}.png", ("nope",)),
    (
        "emtp-bench",
        "render rollout --split {split} --submission {missing} --episode {episode}",
        ("{missing}",),
    ),
    (
        "emtp-bench",
        "render rollout --split {split} --submission {expert} --episode nope",
        ("nope",),
    ),
    # release, compare
    ("emtp-bench", "release --dataset {missing} --out r --answers k.parquet", ("{missing}",)),
    ("emtp-bench", "release --dataset {dataset} --out {file} --answers k.parquet", ("{file}",)),
    ("emtp-bench", "compare {missing}", ("{missing}", "scores.json")),
    ("emtp-bench", "compare {empty} --metric XX", ("'--metric'", "'XX' is not one of")),
    # scenes
    ("emtp-bench", "scenes import --alfred {missing} --out o.parquet", ("not a directory",)),
    ("emtp-bench", "scenes import --alfred {empty} --out {empty}", ("'--out'",)),
    ("emtp-bench", "scenes import --alfred {empty} --out o --floor-plans a,b", ("numbers",)),
    ("emtp-bench", "scenes generate --n 0 --seed 0 --out o", ("'--n'", "x>=1")),
    ("emtp-bench", "scenes generate --n 2 --seed -1 --out o", ("'--seed'", "x>=0")),
    ("emtp-bench", "scenes generate --n 2 --seed 0 --kinds garage --out o", ("garage",)),
    ("emtp-bench", "scenes generate --n 2 --seed 0 --out {empty}", ("'--out'",)),
    ("emtp-bench", "scenes generate --n 2 --seed 0 --out o --workers 0", ("'--workers'",)),
    ("emtp-bench", "scenes compose --scenes {missing} --n 1 --seed 0 --out o", ("'--scenes'",)),
    ("emtp-bench", "scenes compose --scenes {scenes} --n 0 --seed 0 --out o", ("'--n'",)),
    ("emtp-bench", "scenes compose --scenes {scenes} --n 1 --seed 0 --out o --kinds x", ("'x'",)),
    # schemas
    ("emtp-bench", "schemas write --out {file}", ("'--out'", "is a file")),
    ("emtp-bench", "schemas check --dir {missing}", ("'--dir'", "does not exist")),
    ("emtp-bench", "schemas check --dir {empty}", ("{empty}",)),
    # tasks
    ("emtp-bench", "tasks --scenes {missing} --out o", ("'--scenes'", "does not exist")),
    ("emtp-bench", "tasks --scenes {scenes} --out o --per-type I=x", ("'--per-type'",)),
    ("emtp-bench", "tasks --scenes {scenes} --out o --mask-levels 0,5", ("'--mask-levels'",)),
    ("emtp-bench", "tasks --scenes {scenes} --out {empty}", ("'--out'", "is a directory")),
    ("emtp-bench", "tasks --scenes {file} --out o", ("{file}",)),
    # emtp-agents
    ("emtp-agents", "list extra", ("unexpected extra argument",)),
    ("emtp-agents", "rn", ("No such command 'rn'",)),
    ("emtp-agents", "run --agent dtd-dta --split {split} --out {empty}", ("'--out'", "directory")),
    ("emtp-agents", "run --agent dtd-dtx --split {split} --out o", ("Did you mean 'dtd-dta'",)),
    ("emtp-agents", "run --agent dtd-dta --split {empty} --out o", ("no episodes.parquet",)),
    ("emtp-agents", "run --agent dtd-dta --split {missing} --out o", ("'--split'",)),
    ("emtp-agents", "run --agent dtd-dta --split {split} --out o --workers 0", ("'--workers'",)),
    ("emtp-agents", "run --agent dtd-dta --split {split} --out o --workers -3", ("'--workers'",)),
    ("emtp-agents", "run --agent dtd-dta --split {split} --out o --limit -1", ("'--limit'",)),
    ("emtp-agents", "run --agent dtd-dta --split {split} --out o --limit 0", ("'--limit'",)),
    # the text agents (docs/text.md)
    ("emtp-agents", "run --agent llm --split {split} --out o --base-url http://x/v1", ("--model",)),
    ("emtp-agents", "run --agent llm --split {split} --out o --model m", ("--base-url",)),
    (
        "emtp-agents",
        "run --agent llm --split {split} --out o --model m --replay {missing}",
        ("'--replay'",),
    ),
    (
        "emtp-agents",
        "run --agent llm --split {split} --out o --model m --replay {empty}",
        ("no *.jsonl",),
    ),
    (
        "emtp-agents",
        "run --agent llm --split {split} --out o --model m --max-tokens 0",
        ("'--max-tokens'",),
    ),
    ("emtp-agents", "run --agent llm --split {split} --out o --model m --mode both", ("'--mode'",)),
    ("emtp-agents", "run --agent text-scripted --split {split} --out o --model m", ("--model",)),
    ("emtp-agents", "run --agent dtd-dta --split {split} --out o --reader gpt", ("'--reader'",)),
    ("emtp-agents", "run --agent random --split {split} --out o --score {file}", ("'--score'",)),
    ("emtp-agents", "run --split {split} --out o", ("Missing option '--agent'",)),
    ("emtp-agents", "suite --split {split} --runs {file}", ("'--runs'", "is a file")),
    ("emtp-agents", "suite --split {split} --runs r --agents dtd-dta,x", ("unknown agent 'x'",)),
    ("emtp-agents", "suite --split {split} --runs r --agents random,random", ("named twice",)),
    ("emtp-agents", "suite --split {split} --runs r --workers 0", ("'--workers'",)),
    ("emtp-agents", "suite --split {split} --runs {read_only}/runs", ("{read_only}",)),
    ("emtp-agents", "learn export --split {missing} --out o", ("{missing}",)),
    ("emtp-agents", "learn train --data {missing} --out m", ("{missing}",)),
    ("emtp-agents", "learn evaluate --model {missing} --data d", ("{missing}",)),
    ("emtp-agents", "report --split {split} --runs {missing}", ("'--runs'", "does not exist")),
    ("emtp-agents", "report --split {split} --runs {runs}", ("'--runs'", "no submissions")),
    ("emtp-agents", "report --split {file} --runs {runs}", ("'--split'", "is a file")),
    ("emtp-agents", "report --split {split} --runs {runs} --chart c.jpg", ("'--chart'", ".png")),
]


def _argv(template: str, places: dict[str, str]) -> list[str]:
    import shlex

    return [part.format(**places) for part in shlex.split(template)]


@pytest.mark.parametrize(("program", "template", "fragments"), CASES, ids=[c[1] for c in CASES])
def test_bad_input_is_one_error_line(places, tmp_path, monkeypatch, program, template, fragments):
    monkeypatch.chdir(tmp_path)  # relative outputs such as 'o' land in a fresh directory
    result = CliRunner().invoke(CLIS[program], _argv(template, places), prog_name=program)
    output = result.output
    assert "Traceback" not in output, output
    assert result.exit_code not in (0, None), output
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    lines = [line for line in output.splitlines() if line.strip()]
    assert len(lines) == 1, output
    assert lines[0].startswith("Error: "), output
    for fragment in fragments:
        assert fragment.format(**places) in lines[0], output
    assert not list(tmp_path.iterdir()), "a failed command left output behind"


def _commands(group: click.Group, prefix: str = "") -> list[str]:
    out = []
    ctx = click.Context(group)
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        path = f"{prefix}{name}"
        if isinstance(command, click.Group):
            out += _commands(command, path + " ")
        else:
            out.append(path)
    return out


@pytest.mark.parametrize("program", sorted(CLIS))
def test_every_command_is_in_the_table(program):
    cases = [template for p, template, _ in CASES if p == program]
    missing = [c for c in _commands(CLIS[program]) if not any(t.startswith(c) for t in cases)]
    assert not missing, f"commands without a bad-input case: {missing}"


@pytest.mark.parametrize("program", sorted(CLIS))
def test_every_help_has_an_example_and_a_version(program):
    cli = CLIS[program]
    result = CliRunner().invoke(cli, ["--version"], prog_name=program)
    assert result.exit_code == 0 and f"{program}, version " in result.output
    for command in ["", *_commands(cli)]:
        result = CliRunner().invoke(cli, [*command.split(), "--help"], prog_name=program)
        assert result.exit_code == 0, result.output
        assert f"Usage: {program} {command}".rstrip() in result.output
        assert re.search(rf"Example:\s+{program} ", result.output), (
            f"{program} {command}: no example"
        )


def test_alfred_for_a_recipe_that_does_not_use_it_warns(places, tmp_path):
    out = tmp_path / "out"
    args = ["build", "--recipe", places["recipe"], "--out", str(out), "--quiet"]
    result = CliRunner().invoke(bench_cli, [*args, "--alfred", places["empty"]])
    assert result.exit_code == 0, result.output
    assert f"Warning: --alfred {places['empty']} is not used: recipe 'tiny'" in result.stderr


def _living(pgid: int) -> list[str]:
    """Processes of the process group that are still running (zombies excluded)."""
    listing = subprocess.run(
        ["ps", "-o", "pid=,stat=,args=", "-g", str(pgid)], capture_output=True, text=True
    ).stdout
    return [line for line in listing.splitlines() if line.split()[1:2] != ["Z"]]


def _spooled(runs: Path) -> bool:
    """Whether a suite writing into ``runs`` has spooled a line (a job came back)."""
    for spool in runs.glob("*.spool*"):
        with contextlib.suppress(FileNotFoundError):
            if spool.stat().st_size > 0:
                return True
    return False


def _as_from_a_terminal() -> None:
    """In the child, before exec: SIGINT handled by default and not blocked, as for a
    command typed at a terminal. A shell without job control starts background commands
    with SIGINT ignored (``cmd &``, nohup), the suite then rightly ignores Ctrl-C too, and
    this test would see it run to the end whatever the code does."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _interrupted_suite(places, runs: Path) -> tuple[int, str, int]:
    """Start a suite writing into ``runs``, press Ctrl-C (SIGINT to its process group) once
    a line is spooled, and return (exit code, stderr, process group id)."""
    command = [sys.executable, "-m", "reference_agents", "suite", "--split", places["split"]]
    command += ["--runs", str(runs), "--workers", "2", "--quiet"]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        env=env,
        preexec_fn=_as_from_a_terminal,
    )
    # Ctrl-C once the first rolled-out lines are spooled: the workers are up and busy
    deadline = time.monotonic() + 120  # a guard against a hang, not a measurement
    while not _spooled(runs) and process.poll() is None:
        assert time.monotonic() < deadline, "no rolled-out line was ever spooled"
        time.sleep(0.1)
    assert process.poll() is None, process.communicate()
    assert len(_living(process.pid)) >= 3  # the suite and its 2 workers
    os.killpg(process.pid, signal.SIGINT)
    try:
        _, stderr = process.communicate(timeout=20)
    except subprocess.TimeoutExpired:  # a Ctrl-C taken inside a pyarrow read can vanish:
        os.killpg(process.pid, signal.SIGINT)  # press it again, as a user would
        _, stderr = process.communicate(timeout=120)
    return process.returncode, stderr.decode(), process.pid


def test_ctrl_c_during_a_suite_aborts_cleanly(places, tmp_path):
    """SIGINT to the whole process group, as a terminal's Ctrl-C sends it. On a loaded
    machine the suite can finish its last jobs before the signal is taken (exit 0, every
    submission written); such an attempt proves nothing and is repeated, up to three."""
    if shutil.which("ps") is None:
        pytest.fail("this test needs ps(1) to list the process group")
    for attempt in range(3):
        runs = tmp_path / f"runs{attempt}"
        code, text, pgid = _interrupted_suite(places, runs)
        finished = code == 0 and not text.strip() and any(runs.glob("*.jsonl"))
        if not finished:
            break
    assert code == 130, text
    assert "Traceback" not in text, text
    assert [line for line in text.splitlines() if line.strip()] == ["Aborted!"], text
    deadline = time.monotonic() + 120
    while _living(pgid):
        assert time.monotonic() < deadline, f"left behind: {_living(pgid)}"
        time.sleep(0.2)
