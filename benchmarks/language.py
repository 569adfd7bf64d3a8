"""Instruction language figures: parser accuracy on ALFRED's human task descriptions and on
the project's labelled instructions, paraphrase round trips, diversity and a grammar check
of generated and human instructions.

Usage: python benchmarks/language.py --alfred ../shared/alfred
       [--splits valid_seen,valid_unseen] [--n 5] [--seed 0] [--errors 0]
       [--recipe recipes/paper.yaml]

``--splits all`` scores every split with annotations (train, valid_seen, valid_unseen);
the bundled lexicon was mined from train, so train figures are in-sample. The valid
descriptions are reported whole, as the development part (three in four) and as the
held-out quarter that ``tests/test_parser_alfred.py`` scores (every fourth description:
never used to develop the parser).

``--build DIR`` reports the instructions a build wrote (DIR is OUT/<recipe>: every split's
task templates and paraphrases): diversity (whole and at ALFRED valid's size), the grammar
check and whether every paraphrase parses back to its task, alone and with its scene's
types; only ALFRED's valid descriptions are read (for the size and their diversity).

``--recipe`` generates the tasks of a recipe (its scenes, houses, KB and task sampler, with
the build's paraphraser) without episodes or demonstrations, and reports their language:
round-trip kept rate, whether every paraphrase parses back to its task, diversity (whole,
and over samples the size of ALFRED's valid descriptions) and the grammar check.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from emtp_bench.kb.store import KnowledgeBase
from emtp_bench.tasks.language.diversity import Diversity, diversity
from emtp_bench.tasks.language.evaluate import (
    Accuracy,
    alfred_examples,
    evaluate_parser,
    group_texts,
    kb_specs,
)
from emtp_bench.tasks.language.grammar import grammar_report
from emtp_bench.tasks.language.paraphrase import Paraphraser, roundtrip_reason
from emtp_bench.tasks.language.parser import InstructionParser
from emtp_bench.tasks.language.wordnet import wordnet_status

FIELDS = ("object", "receptacle", "action", "exact")
LABELLED = Path(__file__).resolve().parents[1] / "tests" / "data" / "instructions.tsv"
MATCHED_DRAWS = 200


def print_accuracy(title: str, accuracy: Accuracy) -> None:
    print(f"\n{title}: {accuracy.n} descriptions")
    print(f"  {'':34s}" + "".join(f"{f:>11s}" for f in FIELDS) + f"{'n':>7s}")
    print(
        f"  {'all':34s}" + "".join(f"{accuracy.rate(f):11.1%}" for f in FIELDS) + f"{accuracy.n:7d}"
    )
    for task in sorted(accuracy.by_task):
        tally = accuracy.by_task[task]
        rates = "".join(f"{tally[f] / tally['n']:11.1%}" for f in FIELDS)
        print(f"  {task:34s}{rates}{tally['n']:7d}")


def print_row(name: str, accuracy: Accuracy) -> None:
    lo, hi = wilson(accuracy.exact, accuracy.n)
    print(
        f"  {name:34s}"
        + "".join(f"{accuracy.rate(f):11.1%}" for f in FIELDS)
        + f"{accuracy.n:7d}   exact 95% CI {lo:.1%}-{hi:.1%}"
    )


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n."""
    if not n:
        return 0.0, 0.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def print_diversity(rows: list[tuple[str, Diversity]]) -> None:
    print("\nDiversity")
    header = ("tasks", "sentences", "tokens", "words", "distinct-1", "distinct-2", "per task")
    print(f"  {'':34s}" + "".join(f"{h:>11s}" for h in header))
    for name, d in rows:
        values = (d.tasks, d.sentences, d.tokens, d.distinct_words)
        print(
            f"  {name:34s}"
            + "".join(f"{v:11d}" for v in values)
            + f"{d.distinct_1:11.3f}{d.distinct_2:11.3f}{d.mean_per_task:11.2f}"
        )


def print_grammar(name: str, texts: list[str]) -> None:
    n, counts = grammar_report(texts)
    faults = ", ".join(f"{k} {v}" for k, v in counts.most_common()) or "none"
    bad = sum(counts.values())
    print(f"  grammar check, {name}: {n} sentences, {bad} rule breaks ({faults})")


def labelled_accuracy(parser: InstructionParser) -> None:
    rows = [
        line.split("\t")
        for line in LABELLED.read_text().splitlines()
        if line and not line.startswith("#")
    ][1:]
    parses = parser.parse_many([r[1] for r in rows])
    by_kind: Counter = Counter()
    right: Counter = Counter()
    for (kind, _text, actions, objects, destination), parsed in zip(rows, parses, strict=True):
        got = (
            parsed.canonical_actions(),
            parsed.objects,
            parsed.destination or "-",
        )
        by_kind[kind] += 1
        right[kind] += got == (tuple(actions.split()), tuple(objects.split()), destination)
    total = sum(right.values())
    lo, hi = wilson(total, len(rows))
    print(f"\nLabelled instructions written for the project ({LABELLED.name}): ")
    print(f"  exact {total}/{len(rows)} ({total / len(rows):.1%}, 95% CI {lo:.1%}-{hi:.1%})")
    print("  " + ", ".join(f"{k} {right[k]}/{by_kind[k]}" for k in by_kind))


def alfred_figures(parser: InstructionParser, opts, splits: list[str]) -> list:
    examples = alfred_examples(opts.alfred, splits)
    start = time.perf_counter()
    accuracy, rows = evaluate_parser(parser, examples)
    wall = time.perf_counter() - start
    print_accuracy(f"Parser on ALFRED task_desc ({','.join(splits)}), with scene types", accuracy)
    print_row("all, with scene types", accuracy)
    print(f"  parsed at {len(examples) / wall:.0f} descriptions/s")
    print_row("all, without scene types", evaluate_parser(parser, examples, grounded=False)[0])
    for split in splits:
        subset = [e for e in examples if e.split == split]
        if subset and len(splits) > 1:
            print_row(split, evaluate_parser(parser, subset)[0])
    valid = [e for e in examples if e.split.startswith("valid")]
    if valid:
        held = valid[::4]
        dev = [e for i, e in enumerate(valid) if i % 4]
        print_row("valid, development (3 in 4)", evaluate_parser(parser, dev)[0])
        print_row("valid, held out (every 4th)", evaluate_parser(parser, held)[0])
    shown = 0
    for example, parsed, verdict in rows:
        if shown >= opts.errors:
            break
        if not verdict["exact"]:
            shown += 1
            print(
                f"  x {example.text!r}: expected {example.actions} {example.object} "
                f"{example.receptacle}; got {parsed.canonical_actions()} {parsed.objects} "
                f"{parsed.destination}"
            )
    return examples


def kb_figures(kb: KnowledgeBase, parser: InstructionParser, opts, examples: list) -> None:
    paraphraser = Paraphraser(kb, parser=parser, wordnet="auto")
    specs = kb_specs(kb, seed=opts.seed)
    start = time.perf_counter()
    results = paraphraser.paraphrase_many(specs, n=opts.n, seed=opts.seed)
    wall = time.perf_counter() - start
    print(f"\nParaphrases: {len(specs)} KB tasks x n={opts.n} (seed {opts.seed})")
    types = Counter(s.task_type for s in specs)
    print("  tasks by type        " + ", ".join(f"{t}: {k}" for t, k in sorted(types.items())))
    print_roundtrip(results, wall)
    print(f"  {wordnet_status().message}")
    templates = [s.template_sentence() for s in specs]
    exact = sum(
        roundtrip_reason(s, parsed) is None
        for s, parsed in zip(specs, parser.parse_many(templates), strict=True)
    )
    print(f"  TaskSpec.template_sentence() parsed back: {exact}/{len(specs)}")
    few = paraphraser.paraphrase_many(specs, n=3, seed=opts.seed)
    print_diversity(
        [
            (f"generated (n={opts.n})", diversity([r.texts for r in results])),
            ("generated (n=3)", diversity([r.texts for r in few])),
            ("template sentences", diversity([[s.template_sentence()] for s in specs])),
            (
                f"ALFRED task_desc ({len({e.split for e in examples})} splits)",
                diversity(group_texts(examples)),
            ),
        ]
    )
    print_grammar(f"generated (n={opts.n})", [t for r in results for t in r.texts])
    print_grammar("ALFRED task_desc", [e.text for e in examples])


def print_roundtrip(results: list, wall: float) -> None:
    candidates = sum(r.candidates for r in results)
    discarded: Counter = Counter()
    for r in results:
        discarded.update(r.discarded)
    accepted = sum(len(r) for r in results)
    faithful = candidates - discarded["duplicate"]
    print(f"  accepted             {accepted} ({accepted / max(1, len(results)):.2f} per task)")
    print(f"  candidates           {candidates} in {wall:.1f} s")
    print(f"  round-trip kept      {accepted / max(1, faithful):.1%} of distinct candidates")
    print("  discarded            " + ", ".join(f"{k} {v}" for k, v in sorted(discarded.items())))
    patterns = Counter(p.pattern for r in results for p in r)
    print("  patterns             " + ", ".join(f"{k} {v}" for k, v in patterns.most_common()))


class RecordingParaphraser:
    """The build's paraphraser (WordNet off) that keeps every result with its scene."""

    def __init__(self, kb: KnowledgeBase, n: int, parser: InstructionParser):
        self.n = n
        self.engine = Paraphraser(kb, parser=parser, wordnet="off")
        self.results: list = []
        self.scenes: list = []

    def __call__(self, specs, seed: int, scene_types=None) -> list[list[str]]:
        results = self.engine.paraphrase_many(list(specs), self.n, seed, scene_types)
        self.results.extend(results)
        self.scenes.extend(scene_types or [None] * len(results))
        return [[p.text for p in result] for result in results]


def recipe_figures(opts, parser: InstructionParser, examples: list) -> None:
    """The language of a recipe's tasks, generated without episodes."""
    from emtp_bench.pipeline import build as pipeline
    from emtp_bench.pipeline.recipe import load_recipe
    from emtp_bench.tasks.sampler import SamplerConfig, SampleReport, task_rows

    recipe = load_recipe(Path(opts.recipe))
    start = time.perf_counter()
    cpu = time.process_time()
    alfred = Path(opts.alfred)
    with tempfile.TemporaryDirectory() as tmp:
        if recipe.get("scenes", "source") == "ai2thor":
            scenes = pipeline.build_scenes(recipe, None, alfred, None)
            assignment = pipeline.assign_splits(recipe, scenes)
            train = pipeline.train_floor_plans(scenes, assignment)
            kb, _source = pipeline.load_kb(recipe, alfred, Path(tmp), train)
        else:
            kb, _source = pipeline.load_kb(recipe, alfred, Path(tmp), None)
            scenes = pipeline.build_scenes(recipe, kb, alfred, None)
            assignment = pipeline.assign_splits(recipe, scenes)
        houses = pipeline.build_houses(recipe, scenes, assignment, None)
        sampler = SamplerConfig(
            per_type=dict(recipe.get("tasks", "per_type", default={"I": 4, "II": 2, "III": 4})),
            mask_levels=tuple(recipe.get("tasks", "mask_levels", default=[0, 1, 2, 3])),
        )
        n = recipe.get("tasks", "paraphrases", default=0)
        recording = RecordingParaphraser(kb, n, InstructionParser(kb))
        rows = []
        report = SampleReport()
        for scene in sorted(scenes + houses, key=lambda s: s.scene_id):
            rows.extend(task_rows(kb, scene, sampler, recipe.seed, report, recording))
    wall = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"\nRecipe {recipe.name} (version {recipe.get('version', default='?')}): {len(rows)} "
        f"tasks of {len(scenes) + len(houses)} scenes, n={n} paraphrases each, generated "
        f"without episodes in {wall:.0f} s wall, {time.process_time() - cpu:.0f} s CPU, "
        f"peak memory {peak:.0f} MiB"
    )
    print_roundtrip(recording.results, wall)
    # every paraphrase of the build parses back to its task (also with its scene's types)
    texts = [
        (r.spec, scene, t)
        for r, scene in zip(recording.results, recording.scenes, strict=True)
        for t in r.texts
    ]
    parser = recording.engine.parser  # over the recipe's KB
    plain = parser.parse_many([t for _s, _c, t in texts])
    grounded = parser.parse_many([t for _s, _c, t in texts], scene_types=[c for _s, c, _t in texts])
    back = sum(roundtrip_reason(s, p) is None for (s, _c, _t), p in zip(texts, plain, strict=True))
    back_g = sum(
        roundtrip_reason(s, p) is None for (s, _c, _t), p in zip(texts, grounded, strict=True)
    )
    print(
        f"  paraphrases parsed back to their task: {back}/{len(texts)} "
        f"(with scene types {back_g}/{len(texts)})"
    )
    report_language(
        [(row.instruction, list(row.paraphrases)) for row in rows], examples, recipe.seed
    )


def report_language(tasks: list[tuple[str, list[str]]], examples: list, seed: int) -> None:
    """Diversity (whole and at ALFRED valid's size) and grammar of ``(template,
    paraphrases)`` per task, beside ALFRED's valid task descriptions."""
    templates = [[template] for template, _ in tasks]
    generated = [paraphrases for _, paraphrases in tasks]
    both = [[template, *paraphrases] for template, paraphrases in tasks]
    human = group_texts(e for e in examples if e.split.startswith("valid"))
    size = sum(len(v) for v in human.values())
    print_diversity(
        [
            ("paraphrases", diversity(generated)),
            ("templates + paraphrases", diversity(both)),
            ("templates", diversity(templates)),
            ("ALFRED valid task_desc", diversity(human)),
        ]
    )
    matched(generated, size, seed)
    matched(both, size, seed, "templates + paraphrases")
    print_grammar("templates", [t for group in templates for t in group])
    print_grammar("paraphrases", [t for group in generated for t in group])


def matched(groups: list[list[str]], size: int, seed: int, name: str = "paraphrases") -> None:
    """Diversity of random sets of tasks holding about ``size`` sentences (ALFRED valid's
    size), over MATCHED_DRAWS draws: the mean and the 2.5-97.5 percentile range."""
    rng = np.random.default_rng([seed, size])
    if not any(groups):
        print(f"  {name}: none in this build")
        return
    per_task = np.mean([len(g) for g in groups])
    k = max(1, int(round(size / per_task)))
    words, d2 = [], []
    for _ in range(MATCHED_DRAWS):
        chosen = rng.choice(len(groups), size=min(k, len(groups)), replace=False)
        d = diversity([groups[int(i)] for i in chosen])
        words.append(d.distinct_words)
        d2.append(d.distinct_2)
    print(
        f"  {name}, {k} tasks drawn {MATCHED_DRAWS} times (about {size} sentences, as "
        f"ALFRED valid): distinct words {np.mean(words):.0f} "
        f"[{np.percentile(words, 2.5):.0f}, {np.percentile(words, 97.5):.0f}], distinct-2 "
        f"{np.mean(d2):.3f} [{np.percentile(d2, 2.5):.3f}, {np.percentile(d2, 97.5):.3f}]"
    )


def build_figures(directory: Path, examples: list) -> None:
    """The language of a built dataset's tasks (templates and paraphrases)."""
    import pandas as pd

    from emtp_bench.pipeline.recipe import load_recipe
    from emtp_bench.scenes.store import read_scenes
    from emtp_bench.tasks.sampler import scene_types_after
    from emtp_bench.tasks.spec import TaskSpec

    cpu = time.process_time()
    scenes = {s.scene_id: s for s in read_scenes(directory / "scenes.parquet")}
    splits = sorted(p.parent.name for p in directory.glob("*/tasks.parquet"))
    rows = pd.concat(
        [pd.read_parquet(directory / s / "tasks.parquet") for s in splits], ignore_index=True
    )
    items = []
    for r in rows.itertuples():
        put = r.put_receptacle if isinstance(r.put_receptacle, str) else None
        spec = TaskSpec(r.task_type, r.action, tuple(r.objects), r.receptacle, put)
        types = scene_types_after(scenes[r.scene_id], frozenset(r.removed_objects))
        items.extend((spec, types, text) for text in r.paraphrases)
    parser = InstructionParser(KnowledgeBase.load(directory / "kb"))
    texts = [t for _s, _c, t in items]
    plain = parser.parse_many(texts)
    grounded = parser.parse_many(texts, scene_types=[c for _s, c, _t in items])
    back = sum(roundtrip_reason(s, p) is None for (s, _c, _t), p in zip(items, plain, strict=True))
    back_g = sum(
        roundtrip_reason(s, p) is None for (s, _c, _t), p in zip(items, grounded, strict=True)
    )
    print(f"\nBuild {directory} ({', '.join(splits)}): {len(rows)} tasks")
    print(
        f"  paraphrases parsed back to their task: {back}/{len(items)} "
        f"(with scene types {back_g}/{len(items)})"
    )
    tasks = [(r.instruction, list(r.paraphrases)) for r in rows.itertuples()]
    report_language(tasks, examples, load_recipe(directory / "recipe.yaml").seed)
    print(f"  {time.process_time() - cpu:.0f} CPU-s")


def main() -> None:
    args = argparse.ArgumentParser(description=__doc__)
    args.add_argument("--alfred", required=True)
    args.add_argument("--splits", default="valid_seen,valid_unseen")
    args.add_argument("--n", type=int, default=5, help="paraphrases per generated task")
    args.add_argument("--seed", type=int, default=0)
    args.add_argument("--errors", type=int, default=0, help="print this many parse errors")
    args.add_argument("--recipe", default=None, help="also report a recipe's task language")
    args.add_argument("--build", default=None, help="only report a built dataset's language")
    opts = args.parse_args()
    if opts.build:
        build_figures(
            Path(opts.build), alfred_examples(opts.alfred, ["valid_seen", "valid_unseen"])
        )
        return
    splits = (
        ["train", "valid_seen", "valid_unseen"] if opts.splits == "all" else opts.splits.split(",")
    )
    kb = KnowledgeBase.bundled()
    start = time.perf_counter()
    parser = InstructionParser(kb)
    print(f"parser ready in {time.perf_counter() - start:.1f} s")
    examples = alfred_figures(parser, opts, splits)
    labelled_accuracy(parser)
    kb_figures(kb, parser, opts, examples)
    if opts.recipe:
        recipe_figures(opts, parser, examples)


if __name__ == "__main__":
    main()
