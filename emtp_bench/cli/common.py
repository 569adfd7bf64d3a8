"""Shared CLI pieces of ``emtp-bench`` and ``emtp-agents``: error translation, console,
progress bars, parameter types for input and output paths, shared options.

Every failure a user can cause ends as one line on stderr (``Error: ...``) and a non-zero
exit code: click's usage errors (2), :class:`EmtpError` (its ``exit_code``), operating
system errors naming a file (1) and Ctrl-C ("Aborted!", 130, as a shell reports SIGINT).
"""

from __future__ import annotations

import contextlib
import errno
import multiprocessing
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import click
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from emtp_bench.errors import EmtpError

console = Console(highlight=False, soft_wrap=True)
err_console = Console(stderr=True, highlight=False, soft_wrap=True)

#: context settings of both command groups: every default is shown in --help
CONTEXT_SETTINGS = {"show_default": True, "max_content_width": 100}
INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for a command stopped by Ctrl-C


def _one_line(text: str) -> str:
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


def error_line(message: str) -> None:
    """Print ``Error: message`` on stderr."""
    err_console.print(f"[bold red]Error:[/] {escape(message)}")


def _stop_workers() -> None:
    """Terminate worker processes still alive (after Ctrl-C or an error), then reap them."""
    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    for child in children:
        child.join(timeout=5)
        if child.is_alive():
            child.kill()
            child.join(timeout=5)


class EmtpGroup(click.Group):
    """A click group that turns every failure a user can cause into one line and an exit
    code: usage errors (with a pointer to ``--help``), :class:`EmtpError`, operating-system
    errors on a named file, and Ctrl-C (``Aborted!``, exit code 130, no worker left
    behind)."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except EmtpError as exc:
            _stop_workers()
            error_line(str(exc))
            sys.exit(exc.exit_code)

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            code = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.UsageError as exc:
            hint = ""
            if exc.ctx is not None:
                hint = f" (see '{exc.ctx.command_path} --help')"
            error_line(_one_line(exc.format_message()).rstrip(".") + hint)
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            error_line(_one_line(exc.format_message()))
            sys.exit(exc.exit_code)
        except click.Abort:
            _stop_workers()
            err_console.print("Aborted!")
            sys.exit(INTERRUPTED)
        except OSError as exc:
            if exc.errno == errno.EPIPE:  # output piped into a command that stopped reading
                sys.exit(1)
            if exc.filename is None:
                raise
            error_line(f"{exc.filename}: {exc.strerror or exc}")
            sys.exit(1)
        except Exception:
            _stop_workers()
            raise
        sys.exit(code if isinstance(code, int) else 0)


# parameter types ----------------------------------------------------------------------------
def _nearest_existing(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path(".")


class OutputPath(click.ParamType):
    """A path the command will create or replace: a file (``kind="file"``) or a directory
    (``kind="dir"``). Fails when an existing path is of the other kind, when a parent is a
    file, or when the nearest existing parent is not writable."""

    def __init__(self, kind: str = "file"):
        if kind not in ("file", "dir"):
            raise ValueError(f"kind must be 'file' or 'dir', got {kind!r}")
        self.kind = kind
        self.name = "file" if kind == "file" else "directory"

    def convert(self, value: Any, param, ctx) -> Path:
        path = Path(value)
        if str(value) == "":
            self.fail(f"expected a {self.name} path, got an empty string", param, ctx)
        if path.exists():
            if self.kind == "file" and path.is_dir():
                self.fail(f"'{path}' is a directory; expected a file to write", param, ctx)
            if self.kind == "dir" and not path.is_dir():
                self.fail(f"'{path}' is a file; expected a directory to write into", param, ctx)
        parent = _nearest_existing(path if self.kind == "dir" else path.parent)
        if not parent.is_dir():
            self.fail(f"'{parent}' is a file, so '{path}' cannot be created", param, ctx)
        if not os.access(parent, os.W_OK | os.X_OK):
            self.fail(f"directory '{parent}' is not writable", param, ctx)
        return path


class InputFile(click.Path):
    """An existing, readable file."""

    def __init__(self) -> None:
        super().__init__(exists=True, dir_okay=False, readable=True, path_type=Path)


class InputDirectory(click.Path):
    """An existing directory."""

    def __init__(self) -> None:
        super().__init__(exists=True, file_okay=False, path_type=Path)


class SplitDirectory(click.Path):
    """A split directory of a built dataset (holding ``episodes.parquet``)."""

    name = "split directory"

    def __init__(self) -> None:
        super().__init__(exists=True, file_okay=False, path_type=Path)

    def convert(self, value: Any, param, ctx) -> Path:
        from emtp_bench.io.parquet import table_exists

        path = Path(super().convert(value, param, ctx))
        if not table_exists(path / "episodes.parquet"):
            inside = sorted(
                p.name
                for p in path.iterdir()
                if p.is_dir() and table_exists(p / "episodes.parquet")
            )
            hint = f"; it holds the splits {', '.join(inside)}" if inside else ""
            self.fail(
                f"'{path}' holds no episodes.parquet; expected a split directory such as "
                f"out/default/test_unseen{hint}",
                param,
                ctx,
            )
        return path


# progress and shared options ---------------------------------------------------------------
@contextlib.contextmanager
def progress_bars(enabled: bool = True) -> Iterator:
    """A callback ``(stage, advance, total)`` drawing one bar per stage (stderr)."""
    if not enabled:
        yield None
        return
    progress = Progress(
        TextColumn("{task.description:<10}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err_console,
        transient=False,
    )
    tasks: dict[str, int] = {}

    def update(stage: str, advance: int, total: int) -> None:
        if stage not in tasks:
            tasks[stage] = progress.add_task(stage, total=total)
        progress.update(tasks[stage], advance=advance)

    with progress:
        yield update


def on_bad_option():
    return click.option(
        "--on-bad",
        type=click.Choice(["error", "warn", "skip"]),
        default="error",
        show_default=True,
        help="Malformed input: stop with an error, or drop it (counted by reason), warning or not.",
    )


def quiet_option():
    return click.option("--quiet", is_flag=True, help="No progress bars.")


def executor_options(func):
    """``--executor local|dask`` and ``--scheduler ADDRESS`` (:mod:`emtp_bench.executors`);
    the command passes both to :func:`~emtp_bench.executors.open_executor`, which refuses
    ``--scheduler`` without ``--executor dask`` in one line."""
    func = click.option(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="Address of a running dask scheduler (HOST:PORT), with --executor dask; "
        "without it, a LocalCluster of --workers processes on this machine.",
    )(func)
    return click.option(
        "--executor",
        type=click.Choice(["local", "dask"]),
        default="local",
        help="Where the jobs run: local processes, or a dask.distributed cluster "
        "(the output does not depend on it).",
    )(func)


def warn(message: str) -> None:
    """Print ``Warning: message`` on stderr."""
    err_console.print(f"[yellow]Warning:[/] {escape(message)}")
