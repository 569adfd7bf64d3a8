"""Writing a figure: the picture format follows the file extension; writes are atomic."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

from emtp_bench.errors import EmtpError
from emtp_bench.io.atomic import atomic_write_bytes

#: file extension -> matplotlib format of the still pictures we write
PICTURE_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf", ".jpg": "jpeg", ".jpeg": "jpeg"}
#: metadata that would make two renders of one scene differ in bytes, dropped
_STABLE_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None}}


class PictureFormatError(EmtpError):
    """An output path whose extension names no picture format we write."""


def picture_format(path: Path | str, allowed: dict[str, str] | None = None) -> str:
    """The format of ``path`` from its extension (case-insensitive); raise
    :class:`PictureFormatError` naming the supported extensions otherwise."""
    table = PICTURE_FORMATS if allowed is None else allowed
    suffix = Path(path).suffix.lower()
    if suffix not in table:
        known = ", ".join(sorted(table))
        got = f"'{suffix}'" if suffix else "no extension"
        raise PictureFormatError(f"{path}: cannot write pictures with {got}; use one of {known}")
    return table[suffix]


def save_figure(fig: Figure, out_path: Path | str, dpi: int) -> Path:
    """Write ``fig`` to ``out_path`` in the format of its extension (atomically)."""
    out_path = Path(out_path)
    fmt = picture_format(out_path)
    buffer = io.BytesIO()
    options = {"metadata": _STABLE_METADATA[fmt]} if fmt in _STABLE_METADATA else {}
    with matplotlib.rc_context({"svg.hashsalt": "emtp_bench"}):  # stable SVG element ids
        fig.savefig(buffer, format=fmt, dpi=dpi, **options)
    atomic_write_bytes(out_path, buffer.getvalue())
    return out_path
