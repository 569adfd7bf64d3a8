"""The single source of randomness.

Every random draw in emtp_bench comes from :func:`make_rng`, a numpy ``Generator``
derived from one integer seed and a tuple of keys (stage name, scene id, ...). The keys
are hashed with SHA-256, so the stream for ``(seed, "tasks", "FloorPlan1")`` does not depend
on the order in which scenes are processed, on the process that runs them, or on
``PYTHONHASHSEED``.
"""

from __future__ import annotations

import hashlib

import numpy as np


def key_entropy(*keys: object) -> list[int]:
    """Stable 32-bit words derived from ``keys`` (SHA-256 of their ``repr``)."""
    digest = hashlib.sha256("\x1f".join(repr(k) for k in keys).encode("utf-8")).digest()
    return [int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4)]


def make_rng(seed: int, *keys: object) -> np.random.Generator:
    """A PCG64 generator for ``seed`` and the sub-stream named by ``keys``."""
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        from emtp_bench.errors import EmtpError

        raise EmtpError(f"seed must be a non-negative integer, got {seed!r}")
    sequence = np.random.SeedSequence([int(seed), *key_entropy(*keys)])
    return np.random.Generator(np.random.PCG64(sequence))


def choice_cdf(p: np.ndarray) -> np.ndarray:
    """The cumulative table ``Generator.choice(n, p=p)`` draws from (``p``: float64
    probabilities, checked by the caller), for :func:`draw_index`."""
    cdf = np.asarray(p, dtype=np.float64).cumsum()
    cdf /= cdf[-1]
    return cdf


def draw_index(rng: np.random.Generator, cdf: np.ndarray) -> int:
    """``int(rng.choice(len(cdf), p=p))`` for ``cdf = choice_cdf(p)``: the same index from
    the same one uniform draw, without re-checking ``p`` on every call."""
    return int(cdf.searchsorted(rng.random(), side="right"))
