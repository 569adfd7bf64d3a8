"""Loading spaCy (emtp_bench.nlp): PyTorch hidden while spaCy is imported, importable after."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from emtp_bench.nlp import _without_torch


def test_without_torch_hides_torch_only_within_the_block():
    # in a fresh process: other tests may have imported PyTorch into this one
    code = textwrap.dedent(
        """
        import sys
        from emtp_bench.nlp import _without_torch
        with _without_torch():
            try:
                import torch
                hidden = False
            except ImportError:
                hidden = True
        print(hidden, "torch" in sys.modules)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "False"]


def test_without_torch_leaves_an_imported_torch():
    sentinel = object()
    saved = sys.modules.get("torch")
    sys.modules["torch"] = sentinel  # type: ignore[assignment]
    try:
        with _without_torch():
            assert sys.modules["torch"] is sentinel
        assert sys.modules["torch"] is sentinel
    finally:
        if saved is None:
            del sys.modules["torch"]
        else:
            sys.modules["torch"] = saved


def test_english_pipeline_loads_without_importing_torch():
    pytest.importorskip("spacy")
    code = textwrap.dedent(
        """
        import sys
        from emtp_bench.nlp import load_english
        doc = load_english()("Put the washed apple in the fridge.")
        print("torch" in sys.modules, [t.dep_ for t in doc][0])
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "ROOT"]
