"""The private answer key of a public release, read for scoring (docs/release.md).

A public split's ``episodes.parquet`` holds :class:`~emtp_bench.records.release.
PublicEpisodeRow` rows: no goal, no L, no mask. The host scores it against the key
written by ``emtp-bench release``, whose sha256 the public manifest records; a key that
does not match the release it is used with is refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from emtp_bench.errors import EmtpError, InputError
from emtp_bench.io.manifest import MANIFEST_NAME, Manifest, sha256_file
from emtp_bench.io.parquet import read_table, table_schema
from emtp_bench.records.release import AnswerRow, PublicEpisodeRow

PUBLIC_TABLE = PublicEpisodeRow.__table_name__  # type: ignore[attr-defined]
ANSWERS_SHA_KEY = "answers_sha256"


def is_public_split(split_dir: Path | str) -> bool:
    """Whether ``split_dir/episodes.parquet`` is a released split's (answers withheld)."""
    path = Path(split_dir) / "episodes.parquet"
    try:
        metadata = table_schema(path).metadata or {}
    except EmtpError:
        return False
    return metadata.get(b"table", b"").decode() == PUBLIC_TABLE


class AnswerKey:
    """Rows of an answer key by public episode id, with the key file's sha256."""

    def __init__(self, path: Path | str):
        self.path = Path(path)
        table = read_table(self.path, AnswerRow)
        self.sha256 = sha256_file(self.path)
        self.rows: dict[str, dict[str, Any]] = {}
        for row in table.to_pylist():
            if row["episode_id"] in self.rows:
                raise InputError(self.path, "episode_id", "one row per episode", row["episode_id"])
            self.rows[row["episode_id"]] = row

    def check_release(self, split_dir: Path | str) -> None:
        """Refuse a key whose sha256 is not the one the split's release manifest records."""
        root = Path(split_dir).parent
        manifest = Manifest.read(root)
        recorded = manifest.provenance.get(ANSWERS_SHA_KEY)
        if recorded != self.sha256:
            raise InputError(
                self.path,
                None,
                f"the answer key of the release in {root} (sha256 {str(recorded)[:12]}... in "
                f"its {MANIFEST_NAME})",
                f"a key with sha256 {self.sha256[:12]}...",
            )

    def row(self, episode_id: str, where: Path) -> dict[str, Any]:
        found = self.rows.get(episode_id)
        if found is None:
            raise InputError(self.path, "episode_id", f"a row for episode {episode_id} of {where}")
        return found
