"""Loading spaCy (emtp_bench.nlp): PyTorch hidden while spaCy is imported, importable after."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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


RULER_SENTENCES = (
    "Put the washed apple in the fridge.",
    "There's an apple on the counter; gets it and got it!",
    "I ain't gonna let's go, y'all, c'm on, we gotta wash it.",
    "Could you please heat the bread?  \n Then put it away.",
    "The mug is dirty. Clean it, thanks.",
    "",
    "   ",
)
RULER_WORDS = (
    "put heat cool clean the a mug apple bread fridge is are was 's 're there it "
    "gon na got ta let c'm on y' all ai n't , . ? ! ; then please"
).split()


def _ruler_docs(texts):
    """Docs of ``texts`` as the attribute ruler receives them (tagged and parsed)."""
    from emtp_bench.nlp import load_english

    nlp = load_english().nlp
    return nlp.get_pipe("attribute_ruler"), list(
        nlp.pipe(texts, disable=["attribute_ruler", "lemmatizer"])
    )


def test_ruler_index_is_installed_and_matches_spacy_on_sentences():
    pytest.importorskip("spacy")
    from spacy.pipeline import AttributeRuler

    from emtp_bench.nlp import RulerIndex

    ruler, docs = _ruler_docs(RULER_SENTENCES)
    assert isinstance(ruler.match.__self__, RulerIndex)
    for doc in docs:
        assert ruler.match(doc) == AttributeRuler.match(ruler, doc), doc.text


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.sampled_from(RULER_WORDS), max_size=14), min_size=1, max_size=8))
def test_ruler_index_matches_spacy_on_random_word_strings(sentences):
    pytest.importorskip("spacy")
    from spacy.pipeline import AttributeRuler

    ruler, docs = _ruler_docs([" ".join(words) for words in sentences])
    for doc in docs:
        assert ruler.match(doc) == AttributeRuler.match(ruler, doc), doc.text


def test_ruler_index_refuses_patterns_it_does_not_read():
    spacy = pytest.importorskip("spacy")
    from emtp_bench.nlp import index_attribute_ruler

    nlp = spacy.blank("en")
    ruler = nlp.add_pipe("attribute_ruler")
    ruler.add([[{"LOWER": {"IN": ["ok", "fine"]}}, {"IS_SPACE": False}]], {"LEMMA": "good"})
    assert index_attribute_ruler(ruler)
    doc = nlp("ok then, fine")
    assert [t.lemma_ for t in doc] == ["good", "", "", ""]
    ruler.add([[{"LENGTH": 4}]], {"LEMMA": "four"})
    assert not index_attribute_ruler(ruler)  # the ruler's own matcher again
    assert [t.lemma_ for t in nlp("ok then, fine")] == ["good", "four", "", "four"]


def _lemmas_both_ways(texts):
    """Lemmas of ``texts`` from the pipeline (the memo) and from spaCy's own lemmatizer."""
    from emtp_bench.nlp import LemmaMemo, load_english

    nlp = load_english().nlp
    lemmatizer = nlp.get_pipe("lemmatizer")
    assert isinstance(lemmatizer.pipe.__self__, LemmaMemo)
    fast = [[t.lemma_ for t in doc] for doc in nlp.pipe(texts)]
    plain = [
        [t.lemma_ for t in type(lemmatizer).__call__(lemmatizer, doc)]
        for doc in nlp.pipe(texts, disable=["lemmatizer"])
    ]
    return fast, plain


def test_lemma_memo_matches_spacy_on_sentences():
    pytest.importorskip("spacy")
    fast, plain = _lemmas_both_ways(RULER_SENTENCES)
    assert fast == plain
    assert "be" in fast[1] and "go" in fast[2]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.sampled_from(RULER_WORDS), max_size=14), min_size=1, max_size=8))
def test_lemma_memo_matches_spacy_on_random_word_strings(sentences):
    pytest.importorskip("spacy")
    fast, plain = _lemmas_both_ways([" ".join(words) for words in sentences])
    assert fast == plain


def _arrays_both_ways(texts):
    """Token arrays (tags, morphology, lemmas, dependencies) of ``texts`` from the
    pipeline, and from spaCy's own attribute ruler and lemmatizer."""
    from spacy.attrs import DEP, HEAD, LEMMA, MORPH, POS, TAG
    from spacy.pipeline import AttributeRuler

    from emtp_bench.nlp import load_english

    nlp = load_english().nlp
    ruler, lemmatizer = nlp.get_pipe("attribute_ruler"), nlp.get_pipe("lemmatizer")
    attrs = [POS, TAG, MORPH, LEMMA, DEP, HEAD]
    fast = [doc.to_array(attrs).tolist() for doc in nlp.pipe(texts)]
    plain = []
    for doc in nlp.pipe(texts, disable=["attribute_ruler", "lemmatizer"]):
        AttributeRuler.set_annotations(ruler, doc, AttributeRuler.match(ruler, doc))
        plain.append(type(lemmatizer).__call__(lemmatizer, doc).to_array(attrs).tolist())
    return fast, plain


def test_pipeline_annotations_match_spacy_on_sentences():
    pytest.importorskip("spacy")
    fast, plain = _arrays_both_ways(RULER_SENTENCES)
    assert fast == plain


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.sampled_from(RULER_WORDS), max_size=14), min_size=1, max_size=8))
def test_pipeline_annotations_match_spacy_on_random_word_strings(sentences):
    pytest.importorskip("spacy")
    fast, plain = _arrays_both_ways([" ".join(words) for words in sentences])
    assert fast == plain


def test_cached_docs_keep_no_batch_tensor_and_read_as_uncached_docs():
    """The cached pipeline's docs have their tok2vec tensor emptied (a view of the whole
    batch's array otherwise) and the same annotations as the uncached pipeline's."""
    pytest.importorskip("spacy")
    from spacy.attrs import DEP, HEAD, LEMMA, POS, TAG

    from emtp_bench.nlp import load_english

    cached = load_english()
    texts = [f"{s} ({k})" for k, s in enumerate(RULER_SENTENCES)]
    docs = list(cached.pipe(texts))
    plain = list(cached.nlp.pipe(texts))
    assert all(doc.tensor.size == 0 for doc in docs)
    assert all(doc.tensor.size > 0 for doc in plain)
    attrs = [POS, TAG, LEMMA, DEP, HEAD]
    assert [d.to_array(attrs).tolist() for d in docs] == [d.to_array(attrs).tolist() for d in plain]
