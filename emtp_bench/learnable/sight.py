"""Compiled visibility for the learnable environment: :func:`pairs`, :func:`pair_visibility`
and :func:`visibility_matrix` of :mod:`emtp_bench.scenes.visibility`, equal to those of
:mod:`emtp_bench.scenes.geometry` (tested on random footprints in
``tests/test_learnable_fast.py``).
"""

from __future__ import annotations

from emtp_bench.scenes.visibility import pair_visibility, pairs, visibility_matrix

__all__ = ["pair_visibility", "pairs", "visibility_matrix"]
