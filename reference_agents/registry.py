"""Agent names and their configurations.

A planner name is ``<decomposition>-<allocation>[-nocomm]`` with decomposition ``ftd``,
``dtd`` or ``oracle`` and allocation ``random``, ``init``, ``fta``, ``dta``, ``oracle_fta``
or ``oracle_dta``: ``dtd-dta``, ``ftd-fta``, ``oracle-oracle_dta``, ``dtd-dta-nocomm``.
``single-<decomposition>[-<allocation>]`` lets agent 0 act alone (the others stop at step
0); its allocation defaults to DTA (Oracle-FTA for ``single-oracle``, as in the
paper's Table IV) and it has nobody to talk to. ``random`` is the
random-action baseline.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

from emtp_bench import EmtpError
from reference_agents.allocation import ALLOCATIONS
from reference_agents.decomposition import DECOMPOSITIONS


class UnknownAgentError(EmtpError):
    """An agent name that does not parse."""


@dataclass(frozen=True)
class AgentConfig:
    name: str
    kind: str  # planner or random
    decomposition: str = "dtd"
    allocation: str = "dta"
    communication: bool = True
    single: bool = False


#: display names, decompositions in the paper's column order
TD_NAMES = {"oracle": "Oracle-TD", "ftd": "FTD", "dtd": "DTD"}
TA_NAMES = {
    "random": "Random",
    "init": "Init",
    "fta": "FTA",
    "dta": "DTA",
    "oracle_fta": "Oracle-FTA",
    "oracle_dta": "Oracle-DTA",
}
TABLE_III = tuple(f"{td}-{ta}" for ta in ALLOCATIONS for td in TD_NAMES)
TABLE_IV = (
    "single-oracle",
    "oracle-oracle_fta-nocomm",
    "oracle-oracle_fta",
    "single-dtd",
    "dtd-dta-nocomm",
    "dtd-dta",
)
LISTED: tuple[str, ...] = tuple(dict.fromkeys(("random", *TABLE_III, *TABLE_IV)))


def parse_agent(name: str) -> AgentConfig:
    """The configuration of an agent name (see the module docstring)."""
    text = name.strip().lower()
    if text == "random":
        return AgentConfig("random", "random", communication=False)
    parts = text.split("-")
    single = parts[0] == "single"
    if single:
        parts = parts[1:]
    comm = True
    if parts and parts[-1] == "nocomm":
        comm = False
        parts = parts[:-1]
    if single and len(parts) == 1 and parts[0] in DECOMPOSITIONS:
        parts.append("oracle_fta" if parts[0] == "oracle" else "dta")
    if len(parts) != 2 or parts[0] not in DECOMPOSITIONS or parts[1] not in ALLOCATIONS:
        close = difflib.get_close_matches(text, LISTED, n=3, cutoff=0.5)
        hint = f" Did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        raise UnknownAgentError(
            f"unknown agent '{name}': expected random, <td>-<ta>[-nocomm] or "
            f"single-<td>[-<ta>] with td in {', '.join(DECOMPOSITIONS)} and ta in "
            f"{', '.join(ALLOCATIONS)}.{hint}"
        )
    return AgentConfig(text, "planner", parts[0], parts[1], comm and not single, single)


def describe(config: AgentConfig) -> str:
    """One line saying what an agent does."""
    if config.kind == "random":
        return "uniform random actions among those the action mask allows (never Stop)"
    td = TD_NAMES[config.decomposition]
    ta = TA_NAMES[config.allocation]
    who = "one agent acting" if config.single else "three agents"
    if config.single:
        return f"{td} + {ta}, {who}"
    comm = "with communication" if config.communication else "without communication"
    return f"{td} + {ta}, {who}, {comm}"
