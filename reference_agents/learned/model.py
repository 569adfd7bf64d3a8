"""The learned planner's networks (PyTorch; the ``learn`` extra), small versions of the
paper's parts (Section V, Appendix B):

* ``SceneEncoder``: 1x1 conv to ``channels``, three 3x3 stride-2 convs (33 -> 17 -> 9 -> 5
  cells), a linear layer to the feature vector ``sm``; pre-trained on the paper's query
  "is there an instance of type c in sub-region r" (3 x 3 sub-regions of the window, a
  binary head ``query``);
* receptacle predictor: the instruction embedding ``k`` (task type, action, the object
  slot's type and the explicit receptacle) attends over the teammates' ``sm``; an LSTM cell
  fuses the two and ``F_d`` gives logits over type ids, per instruction object slot;
* distance predictor: each type's embedding ``o_c`` attends over the agent's 5 x 5 conv
  features; an LSTM cell fuses ``(att, o_c)`` and ``DisP`` (linear layers on ``sm`` and the
  fused vector) gives the path distance to type c in units of ``DISTANCE_SCALE`` steps;
* communication: sub-task embedding ``s`` attends over the agent's conv features
  (``atts``); an LSTM cell fuses ``(atts, s, a_prev)`` into ``f``; a multi-head attention
  layer over the agents of a step gives ``c``;
* sub-goal predictor ``F_p``: an LSTM cell over ``(f, s, a_prev, atts, c)`` and heads for
  dx (9 classes), dy (9), rotation (4) and stop (1 logit).

The samples are single steps, so each LSTM cell runs one step from a zero state (no
recurrence across steps): a stated simplification of the paper's LSTMs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from emtp_bench.learnable.semantic_map import N_CHANNELS
from emtp_bench.learnable.spaces import N_SUBGOAL
from emtp_bench.learnable.vocab import MAX_OBJECTS, N_TYPES

DISTANCE_SCALE = 10.0  # distances are predicted in tens of low-level steps
REGIONS = 3  # the query's sub-regions per axis
N_VERBS = 6  # 0 none, 1-5 interaction kind + 1


@dataclass(frozen=True)
class ModelConfig:
    channels: int = 32
    hidden: int = 64
    heads: int = 4

    def to_dict(self) -> dict:
        return asdict(self)


def _attend(query: torch.Tensor, keys: torch.Tensor, mask: torch.Tensor | None = None):
    """Scaled dot-product attention of ``query`` (..., d) over ``keys`` (..., n, d)."""
    scores = (keys @ query.unsqueeze(-1)).squeeze(-1) / keys.shape[-1] ** 0.5
    if mask is not None:
        scores = scores.masked_fill(~mask, -1e9)
    weights = torch.softmax(scores, dim=-1)
    return (weights.unsqueeze(-1) * keys).sum(-2)


class SceneEncoder(nn.Module):
    def __init__(self, config: ModelConfig):
        super().__init__()
        c, h = config.channels, config.hidden
        self.reduce = nn.Conv2d(N_CHANNELS, c, 1)
        self.convs = nn.Sequential(
            nn.Conv2d(c, c, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(c, c, 3, stride=2, padding=1),
            nn.ReLU(),
            nn.Conv2d(c, h, 3, stride=2, padding=1),
            nn.ReLU(),
        )
        self.feature = nn.Linear(h * 25, h)
        self.query = nn.Linear(h, N_TYPES * REGIONS * REGIONS)

    def forward(self, maps: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """maps (B, 126, 33, 33) float -> (sm (B, h), spatial features (B, 25, h))."""
        grid = self.convs(torch.relu(self.reduce(maps)))
        spatial = grid.flatten(2).transpose(1, 2)
        return torch.relu(self.feature(grid.flatten(1))), spatial


def region_bits(maps: np.ndarray) -> np.ndarray:
    """(B, N_TYPES * 9) float32 from uint8 maps (B, C, 33, 33): :func:`region_targets`
    computed on the unpacked bits (the window's side is a multiple of ``REGIONS``)."""
    b, _, height, width = maps.shape
    types = maps[:, :N_TYPES].reshape(
        b, N_TYPES, REGIONS, height // REGIONS, REGIONS, width // REGIONS
    )
    return types.max(axis=(3, 5)).reshape(b, -1).astype(np.float32)


def region_targets(maps: torch.Tensor) -> torch.Tensor:
    """(B, N_TYPES * 9) float: type c is somewhere in sub-region r of the window."""
    types = maps[:, :N_TYPES]
    b, c, height, width = types.shape
    if height % REGIONS or width % REGIONS:
        return nn.functional.adaptive_max_pool2d(types, REGIONS).flatten(1)
    blocks = types.reshape(b, c, REGIONS, height // REGIONS, REGIONS, width // REGIONS)
    return blocks.amax(dim=(3, 5)).flatten(1)  # the same as adaptive max pooling


class Planner(nn.Module):
    """Every part of the learned planner (see the module docstring)."""

    def __init__(self, config: ModelConfig | None = None):
        super().__init__()
        self.config = config or ModelConfig()
        h = self.config.hidden
        self.encoder = SceneEncoder(self.config)
        self.types = nn.Embedding(N_TYPES + 1, h)
        self.task_types = nn.Embedding(5, h)
        self.actions = nn.Embedding(6, h)
        self.verbs = nn.Embedding(N_VERBS, h)
        self.prev = nn.Embedding(N_SUBGOAL + 1, h)
        self.results = nn.Embedding(32, h)
        self.task = nn.Linear(4 * h, h)
        self.recep_lstm = nn.LSTMCell(2 * h, h)
        self.recep_head = nn.Linear(h, N_TYPES + 1)
        self.dist_lstm = nn.LSTMCell(2 * h, h)
        self.dist_head = nn.Sequential(nn.Linear(2 * h, h), nn.ReLU(), nn.Linear(h, 1))
        self.subtask = nn.Linear(3 * h, h)
        self.fuse = nn.LSTMCell(3 * h + h, h)
        self.communication = nn.MultiheadAttention(h, self.config.heads, batch_first=True)
        self.policy = nn.LSTMCell(5 * h, h)
        self.dx = nn.Linear(h, 9)
        self.dy = nn.Linear(h, 9)
        self.rot = nn.Linear(h, 4)
        self.stop = nn.Linear(h, 1)

    def encode(self, maps: torch.Tensor):
        return self.encoder(maps)

    def receptacles(self, sm: torch.Tensor, instruction: torch.Tensor, present: torch.Tensor):
        """Logits (G, MAX_OBJECTS, N_TYPES + 1) per group of agents: sm (G, A, h),
        instruction (G, 8) ids, present (G, A) bool."""
        e = self.types
        base = [self.task_types(instruction[:, 0]), self.actions(instruction[:, 1])]
        explicit = e(instruction[:, -1])
        out = []
        for slot in range(MAX_OBJECTS):
            k = torch.relu(self.task(torch.cat([*base, e(instruction[:, 2 + slot]), explicit], -1)))
            att = _attend(k, sm, present)
            hidden, _ = self.recep_lstm(torch.cat([k, att], -1))
            out.append(self.recep_head(hidden))
        return torch.stack(out, 1)

    def distances(
        self, sm: torch.Tensor, spatial: torch.Tensor, types: torch.Tensor | None = None
    ) -> torch.Tensor:
        """(B, C): predicted steps / DISTANCE_SCALE to every type (C = N_TYPES), or to the
        type channels ``types`` (C = len(types)), per agent."""
        b, h = sm.shape
        table = self.types.weight[1:] if types is None else self.types.weight[1:][types]
        c = table.shape[0]
        o = table.unsqueeze(0).expand(b, c, h)  # (B, C, h)
        scores = torch.softmax(o @ spatial.transpose(1, 2) / h**0.5, -1)  # (B, C, 25)
        att = scores @ spatial  # (B, C, h)
        fused, _ = self.dist_lstm(torch.cat([att, o], -1).reshape(b * c, 2 * h))
        both = torch.cat([sm.unsqueeze(1).expand(b, c, h), fused.reshape(b, c, h)], -1)
        return self.dist_head(both).squeeze(-1)

    def distance_pairs(
        self, sm: torch.Tensor, spatial: torch.Tensor, rows: torch.Tensor, channels: torch.Tensor
    ) -> torch.Tensor:
        """(P,): :meth:`distances` of agent ``rows[p]`` to type channel ``channels[p]`` only
        (the same values, for the pairs a loss needs)."""
        h = sm.shape[-1]
        o = self.types.weight[1:][channels]  # (P, h)
        keys = spatial[rows]  # (P, 25, h)
        scores = torch.softmax((keys @ o.unsqueeze(-1)).squeeze(-1) / h**0.5, -1)  # (P, 25)
        att = (scores.unsqueeze(-1) * keys).sum(1)
        fused, _ = self.dist_lstm(torch.cat([att, o], -1))
        return self.dist_head(torch.cat([sm[rows], fused], -1)).squeeze(-1)

    def subgoals(
        self,
        sm: torch.Tensor,
        spatial: torch.Tensor,
        subtask: torch.Tensor,
        prev: torch.Tensor,
        held: torch.Tensor,
        result: torch.Tensor,
        present: torch.Tensor,
        communicate: bool = True,
    ):
        """Sub-goal logits per agent of groups (G, A): sm (G, A, h), spatial (G, A, 25, h),
        subtask (G, A, 3), prev / held / result (G, A); returns dx, dy, rot, stop. Without
        ``communicate`` each agent's attention sees only itself."""
        g, a, h = sm.shape
        s = torch.relu(
            self.subtask(
                torch.cat(
                    [
                        self.verbs(subtask[..., 0]),
                        self.types(subtask[..., 1]),
                        self.types(subtask[..., 2]),
                    ],
                    -1,
                )
            )
        )
        atts = _attend(s, spatial)  # (G, A, h)
        a_prev = self.prev(prev) + self.types(held) + self.results(result)
        flat = lambda t: t.reshape(g * a, -1)  # noqa: E731
        f, _ = self.fuse(torch.cat([flat(atts), flat(s), flat(a_prev), flat(sm)], -1))
        f = f.reshape(g, a, h)
        if communicate:
            c, _ = self.communication(f, f, f, key_padding_mask=~present)
        else:
            alone = ~torch.eye(a, dtype=torch.bool)  # True: not attended
            c, _ = self.communication(f, f, f, attn_mask=alone)
        hidden, _ = self.policy(
            torch.cat([flat(f), flat(s), flat(a_prev), flat(atts), flat(c)], -1)
        )
        return self.dx(hidden), self.dy(hidden), self.rot(hidden), self.stop(hidden).squeeze(-1)
