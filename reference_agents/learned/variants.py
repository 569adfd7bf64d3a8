"""Names of the learned agents: ``learned[-single][-<td>-<ta>][-nocomm]`` (no PyTorch needed
to parse them; :mod:`reference_agents.learned.agent` runs them)."""

from __future__ import annotations

from dataclasses import dataclass

from emtp_bench import EmtpError

DECOMPOSITIONS = ("ftd", "dtd")
ALLOCATIONS = ("fta", "dta")


class UnknownVariantError(EmtpError):
    """A learned agent name that does not parse."""


@dataclass(frozen=True)
class Variant:
    """One learned agent (see the module docstring)."""

    name: str
    decomposition: str = "dtd"
    allocation: str = "dta"
    communication: bool = True
    single: bool = False


def parse_variant(name: str) -> Variant:
    """``learned[-single][-<td>-<ta>][-nocomm]`` -> :class:`Variant`."""
    text = name.strip().lower()
    parts = text.split("-")
    if parts[0] != "learned":
        raise UnknownVariantError(f"unknown learned agent '{name}': it starts with 'learned'")
    parts = parts[1:]
    single = bool(parts) and parts[0] == "single"
    parts = parts[1:] if single else parts
    comm = not (parts and parts[-1] == "nocomm")
    parts = parts if comm else parts[:-1]
    if not parts:
        parts = ["dtd", "dta"]
    if len(parts) != 2 or parts[0] not in DECOMPOSITIONS or parts[1] not in ALLOCATIONS:
        raise UnknownVariantError(
            f"unknown learned agent '{name}': expected learned[-single][-<td>-<ta>][-nocomm] "
            f"with td in {', '.join(DECOMPOSITIONS)} and ta in {', '.join(ALLOCATIONS)}"
        )
    return Variant(text, parts[0], parts[1], comm and not single, single)


#: the learned rows of Tables III and IV
LEARNED_VARIANTS: tuple[str, ...] = (
    *(f"learned-{td}-{ta}" for ta in ALLOCATIONS for td in DECOMPOSITIONS),
    *(f"learned-{td}-{ta}-nocomm" for ta in ALLOCATIONS for td in DECOMPOSITIONS),
    "learned-single",
)
