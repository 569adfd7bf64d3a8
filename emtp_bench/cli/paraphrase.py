"""``emtp-bench paraphrase``: parse an instruction and print round-trip-checked paraphrases."""

from __future__ import annotations

from pathlib import Path

import click
from rich.markup import escape
from rich.table import Table

from emtp_bench.cli.common import InputDirectory, console
from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.tasks.language.paraphrase import Paraphraser
from emtp_bench.tasks.language.parser import InstructionParser, ParsedInstruction
from emtp_bench.tasks.language.reading import spec_from_parse
from emtp_bench.tasks.language.wordnet import MODES, wordnet_status


def _names(values: tuple[str | None, ...]) -> str:
    return ", ".join(v for v in values if v) or "-"


def describe_parse(parsed: ParsedInstruction) -> str:
    return (
        f"actions {_names(parsed.actions)}; objects {_names(parsed.objects)}; "
        f"explicit receptacles {_names(parsed.explicit_receptacles)}"
    )


@click.command("paraphrase")
@click.argument("text")
@click.option("--n", "n", default=5, show_default=True, type=click.IntRange(0, 100))
@click.option("--seed", default=0, show_default=True, type=click.IntRange(0, None))
@click.option(
    "--kb", "kb_dir", type=InputDirectory(), default=None, help="KB directory [default: bundled]."
)
@click.option(
    "--wordnet",
    type=click.Choice(MODES),
    default="auto",
    show_default=True,
    help="WordNet synonyms through NLTK: when its data is installed (auto), required, or off.",
)
@click.option("--show-discarded", is_flag=True, help="Also print the discarded candidates.")
def paraphrase_command(
    text: str, n: int, seed: int, kb_dir: Path | None, wordnet: str, show_discarded: bool
) -> None:
    """Parse TEXT into a task, then print N paraphrases with their sentence pattern.

    The implicit receptacle of the task is the KB's top candidate (there is no scene).

    Example: emtp-bench paraphrase "Heat the bread" --n 3
    """
    kb = KnowledgeBase.bundled() if kb_dir is None else KnowledgeBase.load(kb_dir)
    parser = InstructionParser(kb)
    parsed = parser.parse(text)
    console.print(f"Parse: {describe_parse(parsed)}")
    read = spec_from_parse(parsed, kb, text)
    spec = read.spec
    line = f"Task: Type {spec.task_type} {spec.action} {', '.join(spec.objects)}"
    line += f"; receptacle {spec.receptacle}"
    if spec.put_receptacle:
        line += f"; put receptacle {spec.put_receptacle}"
    console.print(line)
    for note in read.notes:
        console.print(f"  note: {escape(note)}")
    console.print(f"Template: {escape(spec.template_sentence())}")
    paraphraser = Paraphraser(kb, parser=parser, wordnet=wordnet)
    result = paraphraser.paraphrase(spec, n=n, seed=seed)
    table = Table(title=f"Paraphrases (seed {seed})", title_justify="left")
    table.add_column("#", justify="right")
    table.add_column("pattern")
    table.add_column("text")
    for i, p in enumerate(result, start=1):
        table.add_row(str(i), p.pattern, escape(p.text))
    console.print(table)
    if len(result) < n:
        console.print(f"Only {len(result)} of {n} paraphrases after {result.candidates} candidates")
    counts = ", ".join(f"{reason} {k}" for reason, k in sorted(result.discarded.items()))
    console.print(f"Discarded: {counts or 'none'} (of {result.candidates} candidates)")
    if show_discarded:
        for candidate, reason in result.rejected:
            console.print(f"  {reason}: {escape(candidate)}")
    console.print(wordnet_status().message if wordnet != "off" else "WordNet synonyms off")
