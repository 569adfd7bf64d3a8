"""``emtp-agents learn train``: fit the learned planner to exported samples (Easy only).

Losses (paper, Appendix B): ``L_task = alpha L_recep + beta L_dis`` with ``L_dis = L_seen +
lambda L_unseen`` (cross entropy on the receptacle type of every instruction object; mean
squared error on path distances in tens of steps to the types the agent has seen and,
weighted by lambda, to the other types present) and ``L_subgoal = gamma L_x + delta L_y +
theta L_rot + phi L_stop`` (cross entropy on the expert's dx, dy and rotation where its
sub-goal is a move, binary cross entropy on stop), alpha = beta = 1, lambda = 0.1, gamma =
delta = theta = phi = 1. The paper trains the two modules separately; here one optimiser
minimises ``L_task + L_subgoal`` after ``pretrain_epochs`` of the scene encoder alone on
the region query (binary cross entropy). Where the paper is silent: Adam, learning rate
1e-3, batches of 32 steps (all agents of a step together), 10 epochs, one CPU thread.
Deterministic for a seed: ``torch.manual_seed``, deterministic algorithms, the batch
order from a seeded generator.
"""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from emtp_bench import EmtpError
from emtp_bench.io.atomic import atomic_write_bytes, atomic_write_text
from reference_agents.learned.data import SampleSet
from reference_agents.learned.model import DISTANCE_SCALE, ModelConfig, Planner, region_bits
from reference_agents.learned.samples import SETTINGS, unpack_map

WEIGHTS = {
    "alpha": 1.0,
    "beta": 1.0,
    "lambda": 0.1,
    "gamma": 1.0,
    "delta": 1.0,
    "theta": 1.0,
    "phi": 1.0,
}
MODEL_FILE = "model.pt"
CONFIG_FILE = "config.json"


@dataclass
class Groups:
    """Samples grouped by (episode, sub-goal step): ``rows`` (G, A) indices, -1 padding."""

    arrays: dict[str, np.ndarray]
    rows: np.ndarray

    @classmethod
    def of(cls, samples: SampleSet | list[SampleSet], setting: str | None) -> Groups:
        """The groups of one export, or of several (their episodes kept apart)."""
        sets = samples if isinstance(samples, list) else [samples]
        wanted = None if setting is None else SETTINGS.index(setting)
        parts = []
        for k, one in enumerate(sets):
            part = one.arrays(None if wanted is None else (lambda a: a["setting"] == wanted))
            part["episode"] = part["episode"].astype(np.int64) + k * 10_000_000
            parts.append(part)
        arrays = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
        if not len(arrays["episode"]):
            where = ", ".join(str(one.path) for one in sets)
            raise EmtpError(f"{where}: no {setting or ''} samples to train on")
        keys = arrays["episode"] * 1_000_000 + arrays["window"]
        order = np.lexsort((arrays["agent"], keys))
        width = int(arrays["n_agents"].max())
        _, starts = np.unique(keys[order], return_index=True)
        bounds = list(starts) + [len(order)]
        rows = np.full((len(starts), width), -1, dtype=np.int64)
        for g in range(len(starts)):
            members = order[bounds[g] : bounds[g + 1]]
            rows[g, : len(members)] = members
        return cls(arrays, rows)

    def __len__(self) -> int:
        return len(self.rows)

    def batch(self, groups: np.ndarray) -> dict[str, torch.Tensor]:
        rows = self.rows[groups]  # (G, A)
        present = rows >= 0
        safe = np.where(present, rows, 0)
        a = self.arrays
        flat = safe.ravel()
        index = np.flatnonzero(present.ravel())
        bits = unpack_map(a["map_bits"][flat[index]])
        maps = bits.astype(np.float32)
        shape = rows.shape

        def take(name, dtype=torch.long):
            return torch.as_tensor(a[name][flat].reshape(*shape, *a[name].shape[1:])).to(dtype)

        return {
            "maps": torch.from_numpy(maps),  # (P, ...): the present agents' maps only
            "index": torch.from_numpy(index),  # their rows in the flattened (G * A)
            "regions": torch.from_numpy(region_bits(bits)),  # the query's targets, (P, T * 9)
            "present": torch.from_numpy(present),
            "instruction": take("instruction")[:, 0],
            "object_receptacles": take("object_receptacles")[:, 0],
            "subtask": take("subtask"),
            "prev": take("prev_subgoal"),
            "held": take("held"),
            "result": take("last_result"),
            "dx": take("dx"),
            "dy": take("dy"),
            "rot": take("rot"),
            "stop": take("stop", torch.float32),
            "distance": take("distance", torch.float32),
            "seen": take("seen", torch.bool),
        }


def forward(model: Planner, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    g, a = batch["present"].shape
    sm_present, spatial_present = model.encode(batch["maps"])
    h = sm_present.shape[-1]
    index = batch["index"]
    sm = sm_present.new_zeros(g * a, h).index_copy(0, index, sm_present)
    spatial = spatial_present.new_zeros(g * a, *spatial_present.shape[1:])
    spatial = spatial.index_copy(0, index, spatial_present)
    out = {"sm": sm, "query": model.encoder.query(sm_present)}
    sm_g = sm.reshape(g, a, h)
    out["receptacles"] = model.receptacles(sm_g, batch["instruction"], batch["present"])
    # distances only where a target is known (the loss's pairs): (sample, type channel)
    known = (batch["distance"] >= 0) & batch["present"].unsqueeze(-1)
    rows, channels = known.reshape(g * a, -1).nonzero(as_tuple=True)
    out["pairs"] = (rows, channels)
    out["distances"] = model.distance_pairs(sm, spatial, rows, channels)
    dx, dy, rot, stop = model.subgoals(
        sm_g,
        spatial.reshape(g, a, *spatial.shape[1:]),
        batch["subtask"],
        batch["prev"],
        batch["held"],
        batch["result"],
        batch["present"],
    )
    out.update(dx=dx, dy=dy, rot=rot, stop=stop)
    return out


def _mse(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    if not mask.any():
        return pred.sum() * 0.0
    return ((pred - target)[mask] ** 2).mean()


def losses(model: Planner, batch: dict[str, torch.Tensor], pretrain: bool = False):
    """The named losses of one batch and their weighted total (see the module docstring)."""
    out = forward(model, batch)
    present = batch["present"]
    flat_present = present.reshape(-1)
    query = nn.functional.binary_cross_entropy_with_logits(out["query"], batch["regions"])
    if pretrain:
        return {"query": query, "total": query}
    w = WEIGHTS
    recep_target = batch["object_receptacles"]
    slots = (batch["instruction"][:, 2:7] > 0) & (recep_target > 0)
    recep = nn.functional.cross_entropy(out["receptacles"][slots], recep_target[slots])
    rows, channels = out["pairs"]
    target = batch["distance"].reshape(-1, batch["distance"].shape[-1])[rows, channels]
    target = target / DISTANCE_SCALE
    was_seen = batch["seen"].reshape(-1, batch["seen"].shape[-1])[rows, channels]
    seen = _mse(out["distances"], target, was_seen)
    unseen = _mse(out["distances"], target, ~was_seen)
    moves = (batch["dx"] >= 0).reshape(-1) & flat_present
    ce = nn.functional.cross_entropy
    if moves.any():
        lx = ce(out["dx"][moves], batch["dx"].reshape(-1)[moves])
        ly = ce(out["dy"][moves], batch["dy"].reshape(-1)[moves])
        lr = ce(out["rot"][moves], batch["rot"].reshape(-1)[moves])
    else:
        lx = ly = lr = out["dx"].sum() * 0.0
    stop = nn.functional.binary_cross_entropy_with_logits(
        out["stop"][flat_present], batch["stop"].reshape(-1)[flat_present]
    )
    dis = seen + w["lambda"] * unseen
    task = w["alpha"] * recep + w["beta"] * dis
    subgoal = w["gamma"] * lx + w["delta"] * ly + w["theta"] * lr + w["phi"] * stop
    return {
        "recep": recep,
        "dis_seen": seen,
        "dis_unseen": unseen,
        "x": lx,
        "y": ly,
        "rot": lr,
        "stop": stop,
        "task": task,
        "subgoal": subgoal,
        "total": task + subgoal,
    }


@torch.no_grad()
def evaluate(model: Planner, groups: Groups, batch_groups: int = 64) -> dict[str, float]:
    """Receptacle accuracy (first object), distance mean absolute error in steps (types
    present), sub-goal move accuracy (dx, dy and rotation all right) and stop accuracy."""
    model.eval()
    tallies = dict(recep_right=0, recep_n=0, dist_err=0.0, dist_n=0, move_right=0, move_n=0)
    tallies.update(stop_right=0, stop_n=0)
    for lo in range(0, len(groups), batch_groups):
        batch = groups.batch(np.arange(lo, min(len(groups), lo + batch_groups)))
        out = forward(model, batch)
        target = batch["object_receptacles"][:, 0]
        ok = target > 0
        tallies["recep_right"] += int((out["receptacles"][:, 0].argmax(-1)[ok] == target[ok]).sum())
        tallies["recep_n"] += int(ok.sum())
        rows, channels = out["pairs"]
        truth = batch["distance"].reshape(-1, batch["distance"].shape[-1])[rows, channels]
        err = (out["distances"] * DISTANCE_SCALE - truth).abs()
        tallies["dist_err"] += float(err.sum())
        tallies["dist_n"] += int(len(err))
        present = batch["present"].reshape(-1)
        moves = (batch["dx"] >= 0).reshape(-1) & present
        right = (
            (out["dx"].argmax(-1) == batch["dx"].reshape(-1))
            & (out["dy"].argmax(-1) == batch["dy"].reshape(-1))
            & (out["rot"].argmax(-1) == batch["rot"].reshape(-1))
        )
        tallies["move_right"] += int(right[moves].sum())
        tallies["move_n"] += int(moves.sum())
        stop_pred = (out["stop"] > 0).float()
        tallies["stop_right"] += int((stop_pred == batch["stop"].reshape(-1))[present].sum())
        tallies["stop_n"] += int(present.sum())
    model.train()

    def ratio(a, b):
        return tallies[a] / tallies[b] if tallies[b] else float("nan")

    return {
        "receptacle_accuracy": ratio("recep_right", "recep_n"),
        "distance_mae_steps": ratio("dist_err", "dist_n"),
        "move_accuracy": ratio("move_right", "move_n"),
        "stop_accuracy": ratio("stop_right", "stop_n"),
        "samples": tallies["stop_n"],
    }


def seed_everything(seed: int, threads: int = 1) -> torch.Generator:
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)
    torch.set_num_threads(threads)
    generator = torch.Generator()
    generator.manual_seed(seed)
    return generator


def train(
    data_dir: Path | str | list[Path | str],
    out: Path | str,
    epochs: int = 10,
    seed: int = 0,
    valid_dir: Path | str | None = None,
    pretrain_epochs: int = 2,
    batch_groups: int = 32,
    learning_rate: float = 1e-3,
    config: ModelConfig | None = None,
    progress: bool = True,
    threads: int = 1,
) -> dict:
    """Train on the Easy samples of ``data_dir`` (one export or a list); write ``model.pt``
    and ``config.json`` to ``out`` and return the config record (metrics per epoch
    included)."""
    if epochs < 1 or pretrain_epochs < 0:
        raise EmtpError(f"--epochs must be at least 1 (got {epochs}), pretraining at least 0")
    dirs = list(data_dir) if isinstance(data_dir, (list, tuple)) else [data_dir]
    sets = [SampleSet(d) for d in dirs]
    groups = Groups.of(sets, "easy")
    valid = Groups.of(SampleSet(valid_dir), None) if valid_dir is not None else None
    generator = seed_everything(seed, threads)
    model = Planner(config)
    optimiser = torch.optim.Adam(model.parameters(), lr=learning_rate)
    pre_optimiser = torch.optim.Adam(model.encoder.parameters(), lr=learning_rate)
    history = []
    start = time.perf_counter()
    cpu_start = time.process_time()
    n_samples = int((groups.rows >= 0).sum())
    from reference_agents.runner import _progress_bar

    total_epochs = pretrain_epochs + epochs
    final: dict = {}

    def describe(done: int) -> dict:
        """The config record after ``done`` of the ``epochs`` (pre-training included)."""
        seconds = time.perf_counter() - start
        cpu = time.process_time() - cpu_start
        passes = n_samples * (pretrain_epochs + done)
        return {
            "model": model.config.to_dict(),
            "parameters": sum(p.numel() for p in model.parameters()),
            "loss_weights": WEIGHTS,
            "seed": seed,
            "epochs": epochs,
            "epochs_done": done,
            "pretrain_epochs": pretrain_epochs,
            "batch_groups": batch_groups,
            "learning_rate": learning_rate,
            "optimiser": "Adam",
            "threads": threads,
            "cpu_seconds": round(cpu, 1),
            "torch": torch.__version__,
            "data": [str(one.path) for one in sets] if len(sets) > 1 else str(sets[0].path),
            "data_manifest_sha256": (
                [one.sha256 for one in sets] if len(sets) > 1 else sets[0].sha256
            ),
            "train_setting": "easy",
            "train_samples": n_samples,
            "valid": None if valid is None else str(Path(valid_dir)),
            "valid_manifest_sha256": None if valid is None else SampleSet(valid_dir).sha256,
            "seconds": round(seconds, 2),
            "samples_per_second": round(passes / seconds, 1) if seconds else None,
            "samples_per_cpu_second": round(passes / cpu, 1) if cpu else None,
            "history": list(history),
        }

    with _progress_bar(progress, "train", total_epochs) as advance:
        for epoch in range(total_epochs):
            pretrain = epoch < pretrain_epochs
            opt = pre_optimiser if pretrain else optimiser
            order = torch.randperm(len(groups), generator=generator).numpy()
            sums: dict[str, float] = {}
            batches = 0
            for lo in range(0, len(order), batch_groups):
                batch = groups.batch(order[lo : lo + batch_groups])
                named = losses(model, batch, pretrain=pretrain)
                opt.zero_grad()
                named["total"].backward()
                opt.step()
                for k, v in named.items():
                    sums[k] = sums.get(k, 0.0) + float(v.detach())
                batches += 1
            record = {"epoch": epoch + 1, "stage": "pretrain" if pretrain else "train"}
            record.update({k: v / batches for k, v in sums.items()})
            if valid is not None and not pretrain:
                record["valid"] = evaluate(model, valid)
            history.append(record)
            if progress:
                shown = ", ".join(f"{k} {v:.3f}" for k, v in record.items() if isinstance(v, float))
                print(f"epoch {epoch + 1}/{total_epochs} ({record['stage']}): {shown}", flush=True)
            if not pretrain:  # a checkpoint after every epoch; the last one is the model
                final = _save(Path(out), model, describe(epoch + 1 - pretrain_epochs))
            advance(1)
    return final


def _save(out: Path, model: Planner, record: dict) -> dict:
    """Write ``model.pt`` and then ``config.json`` (each atomically) and return the record."""
    out.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    torch.save(model.state_dict(), buffer)
    atomic_write_bytes(out / MODEL_FILE, buffer.getvalue())
    atomic_write_text(out / CONFIG_FILE, json.dumps(record, indent=1, sort_keys=True) + "\n")
    return record


def load_model(model_dir: Path | str) -> tuple[Planner, dict]:
    """The trained planner of ``model_dir`` (in eval mode) and its config record."""
    model_dir = Path(model_dir)
    config_path = model_dir / CONFIG_FILE
    if not config_path.is_file() or not (model_dir / MODEL_FILE).is_file():
        raise EmtpError(
            f"{model_dir}: expected {MODEL_FILE} and {CONFIG_FILE} from 'emtp-agents learn train'"
        )
    record = json.loads(config_path.read_text(encoding="utf-8"))
    model = Planner(ModelConfig(**record["model"]))
    state = torch.load(model_dir / MODEL_FILE, map_location="cpu", weights_only=True)
    model.load_state_dict(state)
    model.eval()
    return model, record
