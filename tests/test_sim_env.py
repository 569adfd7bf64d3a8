"""The PettingZoo ParallelEnv: API conformance, action masks, messages, rewards, truncation."""

from __future__ import annotations

import json
import string
import warnings

import numpy as np
import pytest
import sim_scenes as sc
from gymnasium import spaces
from hypothesis import given
from hypothesis import strategies as st
from pettingzoo.test import parallel_api_test
from pettingzoo.test.render_test import collect_render_results
from pettingzoo.utils.conversions import aec_to_parallel, parallel_to_aec

import emtp_bench
from emtp_bench import make_env
from emtp_bench.errors import EmtpError, UnknownNameError
from emtp_bench.sim import picture
from emtp_bench.sim.actions import Action
from emtp_bench.sim.episode import EpisodeSpec
from emtp_bench.sim.goals import Clause, Goal
from emtp_bench.sim.observe import visible_mask
from emtp_bench.sim.transition import RESULT_CODES, transition

HEAT_APPLE = Goal((Clause(0, "processed", "Apple", ("Microwave",), "heat"),))
NAMES = ["agent_0", "agent_1", "agent_2"]
WAIT, STOP = 3, 4


def episode(scene, starts, goal=HEAT_APPLE, max_steps=40, rules=sc.KITCHEN_RULES):
    return EpisodeSpec("ep", scene, rules, tuple(starts), goal, goal, max_steps)


def kitchen_episode(**kw):
    return episode(sc.kitchen(), [(12, 0, 270), (20, 0, 0), (0, 0, 90)], **kw)


def house_episode(**kw):
    # agents start in the living room (room 1) and at the far end of the kitchen (room 0)
    return episode(sc.house(), [(16, 0, 270), (12, 1, 0), (0, 0, 90)], **kw)


def floor_plan_episode(alfred_root, **kw):
    scene = sc.floor_plan(alfred_root)
    cells = scene.cells
    starts = [(int(cells[k][0]), int(cells[k][1]), 0) for k in (0, len(cells) // 2, -1)]
    return episode(scene, starts, rules=sc.kb_rules(), **kw)


def _api_test(ep, communication):
    env = make_env(ep, communication=communication)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=300)


@pytest.mark.parametrize("communication", [True, False])
@pytest.mark.parametrize("max_steps", [40, 4])
def test_parallel_api_on_hand_built_room(communication, max_steps):
    _api_test(kitchen_episode(max_steps=max_steps), communication)


@pytest.mark.parametrize("communication", [True, False])
def test_parallel_api_on_hand_built_house(communication):
    scene = sc.house()
    assert scene.kind == "house" and [r.room for r in scene.rooms] == [0, 1]
    assert scene.room_of_cell(8, 2) == 0 and scene.room_of_cell(9, 2) == 1
    assert {scene.room_of_cell(*s[:2]) for s in house_episode().starts} == {0, 1}
    _api_test(house_episode(), communication)


@pytest.mark.alfred
@pytest.mark.parametrize("communication", [True, False])
def test_parallel_api_on_floor_plan(alfred_root, communication):
    _api_test(floor_plan_episode(alfred_root), communication)


# -------------------------------------------------------------------------- spaces and obs
def test_spaces_and_action_encoding():
    env = make_env(kitchen_episode())
    n = 8
    assert env.possible_agents == NAMES
    space = env.action_space("agent_1")
    assert isinstance(space, spaces.Dict) and set(space.spaces) == {"action", "message"}
    assert space["action"].n == 5 + 5 * n and env.move_space is space["action"]
    assert space["message"].max_length == 256
    assert {"action": 7, "message": ""} in space and {"action": 7, "message": "hi"} in space
    assert env.action_space("agent_0") is env.action_space("agent_2")
    quiet = make_env(kitchen_episode(), communication=False)
    assert isinstance(quiet.action_space("agent_0"), spaces.Discrete)
    assert quiet.action_space("agent_0").n == 5 + 5 * n
    assert env.decode_action(3) == Action(3)
    assert env.decode_action(5 + 2) == Action(5, 2)  # PickupObject Apple
    assert env.decode_action(5 + 1 * n + 0) == Action(6, 0)  # PutObject Microwave
    assert env.decode_action(5 + 4 * n + 5) == Action(9, 5)  # CleanObject SinkBasin
    for i in range(env.n_actions):
        assert env.encode_action(env.decode_action(i)) == i
    for bad in (-1, 5 + 5 * n):
        with pytest.raises(EmtpError, match="outside"):
            env.decode_action(bad)
    with pytest.raises(EmtpError, match="action_space must be 'low'"):
        make_env(kitchen_episode(), action_space="high")


def test_observation_contents():
    env = make_env(kitchen_episode(), communication=False)
    obs, infos = env.reset(seed=3)
    assert set(obs) == set(NAMES) and infos == {n: {} for n in NAMES}
    o = obs["agent_0"]
    assert set(o) == {"pose", "held", "last_result", "visible", "action_mask"}
    assert o["pose"].tolist() == [12, 0, 270]
    assert o["held"] == 0 and o["last_result"] == 0
    assert o in env.observation_space("agent_0")
    # agent_2 at (0, 0) facing +x sees what lies within 45 degrees of +x and 4 m: the Bread
    # (43.9 degrees, 1.9 m), the Fridge (30 degrees, 2.6 m) and the SinkBasin (22 degrees,
    # 3.5 m); the CounterTop is 46.1 degrees off and the StoveBurner 4.4 m away
    assert obs["agent_2"]["visible"].tolist() == [0, 0, 0, 1, 1, 1, 0, 0]
    apple = 2
    plan = [0] * 7 + [2, 0]
    for a in plan:
        obs, *_ = env.step({"agent_0": a, "agent_1": WAIT, "agent_2": 1})
    o = obs["agent_0"]
    assert o["pose"].tolist() == [5, 1, 0]
    assert o["visible"][apple] == 1 and o["action_mask"][5 + apple] == 1
    obs, *_ = env.step({"agent_0": 5 + apple, "agent_1": 5 + 3, "agent_2": WAIT})
    assert obs["agent_0"]["held"] == apple + 1
    assert obs["agent_0"]["last_result"] == RESULT_CODES.index("ok") + 1
    assert obs["agent_1"]["last_result"] == RESULT_CODES.index("out_of_reach") + 1
    assert obs["agent_0"]["visible"][apple] == 0  # a held object is not seen on the counter
    assert obs["agent_2"]["pose"].tolist() == [0, 0, 0]  # nine RotateLeft from 90


def test_walls_block_sight_in_the_house():
    env = make_env(house_episode(), communication=False)
    env.reset()
    world = env.world
    mw = world.types.index("Microwave")
    # from room 1, facing west at the kitchen wall: the microwave is 2 m away, in the cone,
    # but behind the wall column i = 8
    env.world_state = world.initial_state([(9, 4, 270), (12, 1, 0), (0, 0, 90)])
    assert env._observe(0)["visible"][mw] == 0
    env.world_state = world.initial_state([(7, 4, 270), (12, 1, 0), (0, 0, 90)])
    assert env._observe(0)["visible"][mw] == 1


# -------------------------------------------------------------------------- action masks
def _check_masks(env, rng, n_states, max_checked=None):
    """Walk with masked random actions; at each state every interaction's mask bit says
    exactly whether it succeeds when taken alone (the others Wait)."""
    obs, _ = env.reset()
    world = env.world
    n_agents = len(env.possible_agents)
    checked_ones = checked_zeros = 0
    for _ in range(n_states):
        for idx, name in enumerate(env.possible_agents):
            mask = obs[name]["action_mask"]
            assert mask[:5].tolist() == [1] * 5
            candidates = np.arange(5, env.n_actions)
            if max_checked is not None:
                ones = candidates[mask[5:] == 1]
                zeros = rng.choice(candidates[mask[5:] == 0], size=max_checked, replace=False)
                candidates = np.concatenate([ones, zeros])
            for a in candidates:
                joint = [Action(WAIT)] * n_agents
                joint[idx] = env.decode_action(int(a))
                _, info = transition(world, env.world_state, joint)
                assert (info.results[idx] == "ok") == bool(mask[a]), (
                    idx,
                    joint[idx].text(world.object_ids),
                    info.results[idx],
                )
                checked_ones += int(mask[a])
                checked_zeros += 1 - int(mask[a])
        actions = {}
        for name in env.agents:
            mask = obs[name]["action_mask"].copy()
            mask[STOP] = 0
            mask[:5] = mask[:5] * (rng.random() < 0.5)  # favour interactions when there are any
            if not mask.any():
                mask[:4] = 1
            actions[name] = int(rng.choice(np.flatnonzero(mask)))
        obs, *_ = env.step(actions)
        if not env.agents:
            obs, _ = env.reset()
    return checked_ones, checked_zeros


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_action_mask_matches_what_succeeds_in_the_kitchen(seed):
    # agents start next to the counter and the microwave so that objects move around
    ep = episode(sc.kitchen(), [(5, 4, 0), (1, 4, 0), (4, 3, 0)], max_steps=1000)
    ones, zeros = _check_masks(make_env(ep), np.random.default_rng(seed), 60)
    assert ones >= 30 and zeros >= 1000


def test_action_mask_for_holding_agent_is_exact():
    ep = episode(sc.kitchen(), [(5, 4, 0), (1, 4, 0), (4, 3, 0)])
    env = make_env(ep)
    env.reset()
    obs, *_ = env.step({"agent_0": 5 + 2, "agent_1": WAIT, "agent_2": WAIT})  # pick apple
    n = 8
    mask = obs["agent_0"]["action_mask"]
    # at the counter holding the apple: only PutObject CounterTop (Bread is no receptacle)
    assert np.flatnonzero(mask[5:]).tolist() == [1 * n + 1]
    # agent_1 at the microwave with an empty hand: nothing to pick up there
    assert obs["agent_1"]["action_mask"][5:].sum() == 0
    # agent_2 at (4, 3) facing north: the bread is the only pickupable thing left in reach
    assert np.flatnonzero(obs["agent_2"]["action_mask"][5:]).tolist() == [3]
    env.world_state = env.world_state._replace(
        agents=(env.world_state.agents[0]._replace(pose=env.world.state_of(1, 4, 0)),)
        + env.world_state.agents[1:]
    )
    assert np.flatnonzero(env._mask(0)[5:]).tolist() == [1 * n + 0, 2 * n + 0]  # put, heat


@pytest.mark.alfred
def test_action_mask_matches_what_succeeds_on_floor_plan(alfred_root):
    scene = sc.floor_plan(alfred_root)
    counter = next(o for o in scene.objects if o.type == "CounterTop")
    starts, cells = [], set()
    for p in counter.poses[::3]:
        if (p.i, p.j) not in cells and len(starts) < 3:
            starts.append((p.i, p.j, p.heading))
            cells.add((p.i, p.j))
    ep = episode(scene, starts[:3], rules=sc.kb_rules(), max_steps=1000)
    ones, zeros = _check_masks(make_env(ep), np.random.default_rng(7), 25, max_checked=40)
    assert ones >= 10 and zeros >= 1000


# -------------------------------------------------------------------------- messages
def said(move, message):
    return {"action": move, "message": message}


def test_messages_arrive_at_the_next_step_only_and_not_to_the_sender():
    env = make_env(kitchen_episode(), communication=True)
    obs, _ = env.reset()
    assert [obs[n]["messages"] for n in NAMES] == ["{}"] * 3
    waits = dict.fromkeys(NAMES, WAIT)
    sent = json.dumps({"plan": ["heat", "Apple"], "to": 1})
    obs, *_ = env.step({**waits, "agent_0": said(WAIT, sent)})
    assert obs["agent_0"]["messages"] == "{}"
    for n in ("agent_1", "agent_2"):
        assert json.loads(obs[n]["messages"]) == {"agent_0": sent}
        assert obs[n] in env.observation_space(n)
    obs, *_ = env.step(waits)  # not re-sent: gone
    assert [obs[n]["messages"] for n in NAMES] == ["{}"] * 3
    obs, *_ = env.step(
        {"agent_0": said(WAIT, ""), "agent_1": said(WAIT, "a"), "agent_2": said(WAIT, "b")}
    )
    assert json.loads(obs["agent_0"]["messages"]) == {"agent_1": "a", "agent_2": "b"}
    assert json.loads(obs["agent_1"]["messages"]) == {"agent_2": "b"}
    assert json.loads(obs["agent_2"]["messages"]) == {"agent_1": "a"}


def test_the_older_messages_argument_still_delivers():
    env = make_env(kitchen_episode(), communication=True)
    env.reset()
    waits = dict.fromkeys(NAMES, WAIT)
    obs, *_ = env.step(waits, messages={"agent_1": "a", "nobody": "x"})
    assert json.loads(obs["agent_0"]["messages"]) == {"agent_1": "a"}
    with pytest.raises(EmtpError, match="agent_1: a message both in its action and in messages="):
        env.step({**waits, "agent_1": said(WAIT, "b")}, messages={"agent_1": "c"})


def test_moves_are_integers_or_dicts_and_anything_else_is_one_clear_error():
    env = make_env(kitchen_episode(), communication=True)
    env.reset()
    waits = dict.fromkeys(NAMES, WAIT)
    obs, *_ = env.step({**waits, "agent_0": np.int64(0), "agent_1": np.array(1)})
    assert obs["agent_0"]["pose"].tolist() == [11, 0, 270]
    obs, *_ = env.step({**waits, "agent_0": {"action": 0}})  # the message is optional
    assert obs["agent_0"]["pose"].tolist() == [10, 0, 270]
    bad = [
        ("MoveAhead", "agent_0: an action is an integer move or"),
        (1.0, "got float 1.0"),
        (True, "got bool True"),
        ({"move": 0}, "keys 'action' and optionally 'message', got \\['move'\\]"),
        ({"action": 0, "message": 3}, "'message' must be a string, got int"),
        ({"action": 99}, "outside 0..44"),
    ]
    for action, message in bad:
        with pytest.raises(EmtpError, match=message):
            env.step({**waits, "agent_0": action})


def test_parallel_to_aec_keeps_messages():
    env = parallel_to_aec(make_env(kitchen_episode(), communication=True))
    env.reset(seed=0)
    sent = {name: f"hello from {name}" for name in NAMES}
    for name in env.agent_iter(len(NAMES)):  # one joint step, one agent at a time
        env.step(said(WAIT, sent[name]))
    for name in NAMES:
        obs = env.observe(name)
        assert json.loads(obs["messages"]) == {n: m for n, m in sent.items() if n != name}
    # and back: a parallel env made from the AEC one still carries them
    env = aec_to_parallel(parallel_to_aec(make_env(kitchen_episode(), communication=True)))
    env.reset(seed=0)
    obs, *_ = env.step({n: said(WAIT, sent[n]) for n in NAMES})
    assert json.loads(obs["agent_1"]["messages"]) == {
        "agent_0": sent["agent_0"],
        "agent_2": sent["agent_2"],
    }


def test_sampled_actions_use_the_mask_and_carry_messages():
    env = make_env(kitchen_episode(), communication=True)
    obs, _ = env.reset()
    space = env.action_space("agent_0")
    space.seed(3)
    for _ in range(20):
        sample = space.sample(mask=obs["agent_0"]["action_mask"])
        assert sample in space
        assert obs["agent_0"]["action_mask"][sample["action"]] == 1


def test_messages_are_cut_to_256_printable_characters():
    env = make_env(kitchen_episode(), communication=True)
    env.reset()
    waits = dict.fromkeys(NAMES, WAIT)
    obs, *_ = env.step({**waits, "agent_0": said(WAIT, "é" + "x" * 300 + "\x00")})
    assert json.loads(obs["agent_1"]["messages"]) == {"agent_0": "x" * 256}


def test_stopped_agent_sends_no_more_messages():
    env = make_env(kitchen_episode(), communication=True)
    env.reset()
    obs, _, term, *_ = env.step({"agent_0": said(STOP, "bye"), "agent_1": WAIT, "agent_2": WAIT})
    assert term["agent_0"] and env.agents == ["agent_1", "agent_2"]
    assert json.loads(obs["agent_1"]["messages"]) == {"agent_0": "bye"}  # sent while active
    obs, *_ = env.step({"agent_1": WAIT, "agent_2": WAIT}, messages={"agent_0": "ghost"})
    assert set(obs) == {"agent_1", "agent_2"}
    assert obs["agent_1"]["messages"] == "{}"


def test_no_messages_without_communication():
    env = make_env(kitchen_episode(), communication=False)
    obs, _ = env.reset()
    assert all("messages" not in obs[n] for n in NAMES)
    assert "messages" not in env.observation_space("agent_0").spaces
    obs, *_ = env.step({**dict.fromkeys(NAMES, WAIT), "agent_0": said(WAIT, "hello")})
    assert all("messages" not in obs[n] for n in NAMES)
    assert env._inbox == {}


@pytest.mark.parametrize(
    "n_agents, text",
    [(2, "\x0b" * 256), (3, '"' * 256), (3, "\n" * 256)],
    ids=["vt", "quote", "nl"],
)
def test_longest_messages_stay_inside_the_observation_space(n_agents, text):
    starts = [(12, 0, 270), (20, 0, 0), (0, 0, 90)][:n_agents]
    env = make_env(episode(sc.kitchen(), starts), communication=True)
    env.reset()
    names = NAMES[:n_agents]
    assert all(ch in string.printable for ch in text)
    obs, *_ = env.step(dict.fromkeys(names, said(WAIT, text)))
    for n in names:
        assert obs[n] in env.observation_space(n)


def test_random_messages_stay_inside_the_observation_space():
    rng = np.random.default_rng(5)
    env = make_env(kitchen_episode(), communication=True)
    obs, _ = env.reset()
    letters = np.array(list(string.ascii_letters + string.digits + " {}:,[]"))
    for _ in range(30):
        msgs = {n: "".join(rng.choice(letters, size=int(rng.integers(0, 300)))) for n in NAMES}
        obs, *_ = env.step({n: said(WAIT, msgs[n]) for n in env.agents})
        for n, o in obs.items():
            assert o in env.observation_space(n)


# -------------------------------------------------------------------------- state, render
def test_state_is_a_global_array_inside_its_space():
    env = make_env(kitchen_episode())
    env.reset()
    n_objects = 8
    state = env.state()
    assert state.dtype == np.int64 and state.shape == (1 + 5 * 3 + 4 * n_objects,)
    assert env.state_space.shape == state.shape and state in env.state_space
    assert state[:6].tolist() == [0, 12, 0, 270, 0, 0]  # step, agent_0 pose, empty hand, active
    apple, microwave = 2, 0
    for t, a in enumerate(PLAN[:-1]):
        env.step({"agent_0": a, "agent_1": WAIT, "agent_2": STOP if t == 0 else WAIT})
        assert env.state() in env.state_space
    state = env.state()
    objects = state[16:].reshape(n_objects, 4)
    assert state[0] == len(PLAN) - 1 and state[4] == apple + 1 and state[15] == 1  # A2 stopped
    assert objects[apple].tolist() == [1, 0, 0, 0]  # carried, not yet hot
    env.step({"agent_0": PLAN[-1], "agent_1": WAIT})
    assert env.state()[16:].reshape(n_objects, 4)[apple].tolist() == [1, 1, 0, 0]
    assert objects[microwave][0] == 0  # the microwave stands on no receptacle
    assert parallel_to_aec(make_env(kitchen_episode())).state_space == env.state_space


def test_render_modes_return_a_frame_and_a_text_grid():
    assert make_env(kitchen_episode()).metadata["render_modes"] == ["rgb_array", "ansi"]
    env = make_env(kitchen_episode(), render_mode="rgb_array")
    env.reset()
    frame = env.render()
    # the kitchen is 21 x 6 cells, drawn with a border of one cell at 8 pixels per cell
    assert frame.dtype == np.uint8 and frame.shape == (8 * 8, 23 * 8, 3)
    colours = {tuple(c) for c in frame.reshape(-1, 3).tolist()}
    for rgb in picture.AGENT_RGB[:3] + (picture.WALL_RGB, picture.FLOOR_RGB):
        assert rgb in colours, rgb
    env.step({"agent_0": 0, "agent_1": WAIT, "agent_2": WAIT})
    moved = env.render()
    changed = np.argwhere((moved != frame).any(axis=2))
    assert changed[:, 1].min() >= (11 + 1) * 8 and changed[:, 1].max() < (12 + 2) * 8  # A0 only
    text = make_env(kitchen_episode(), render_mode="ansi")
    text.reset()
    grid = text.render()
    lines = grid.splitlines()
    assert lines[0] == "step 0 of 40" and len(lines) == 1 + 8 + 3
    assert all(len(line) == 23 for line in lines[1:9])
    assert lines[1] == "#" * 23 and lines[2] == "#=o===o===o===o===o==o#"
    assert lines[-3].startswith("0 agent_0 at (i=12, j=0) facing west (-x), holding nothing")
    assert lines[8 - 0 - 1][1 + 12] == "0"  # j = 0 is the row above the bottom border
    assert set("".join(lines[1:9])) <= set("#=.o012")


def test_render_through_pettingzoo_wrappers():
    for mode, kind in (("rgb_array", np.ndarray), ("ansi", str)):
        env = parallel_to_aec(make_env(kitchen_episode(), render_mode=mode))
        assert env.render_mode == mode
        env.action_space("agent_0").seed(0)  # the agents' one space: the sampled actions
        results = collect_render_results(env)
        assert len(results) == 5 and all(isinstance(r, kind) for r in results)
        assert not all(np.array_equal(results[0], r) for r in results[1:])  # agents moved


def test_render_without_a_mode_warns_and_unknown_modes_are_errors():
    env = make_env(kitchen_episode())
    env.reset()
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    with pytest.raises(UnknownNameError, match="unknown render_mode 'rgb'; known: ansi, rgb_array"):
        make_env(kitchen_episode(), render_mode="rgb")


# -------------------------------------------------------------------------- rewards, ends
# agent_0 from (12, 0, 270): seven moves west, turn north, one move, pick the apple, heat
PLAN = [0] * 7 + [2, 0, 5 + 2, 5 + 2 * 8 + 0]


def test_reward_one_at_the_success_step_and_termination():
    env = make_env(kitchen_episode(max_steps=40))
    env.reset()
    for t, a in enumerate(PLAN, start=1):
        obs, rew, term, trunc, info = env.step(
            {"agent_0": a, "agent_1": WAIT, "agent_2": 1 if t % 2 else 2}
        )
        last = t == len(PLAN)
        assert rew == dict.fromkeys(NAMES, 1.0 if last else 0.0), t
        assert term == dict.fromkeys(NAMES, last), t
        assert trunc == dict.fromkeys(NAMES, False), t
        assert info["agent_0"] == {"result": "ok"}
    assert env.success_step == 11 and env.agents == []
    assert env.world_state.step == 11


def test_reward_after_one_agent_stopped():
    env = make_env(kitchen_episode(max_steps=40))
    env.reset()
    _, rew, term, *_ = env.step({"agent_0": PLAN[0], "agent_1": STOP, "agent_2": WAIT})
    assert term == {"agent_0": False, "agent_1": True, "agent_2": False}
    assert rew == dict.fromkeys(NAMES, 0.0)
    for a in PLAN[1:]:
        _, rew, term, trunc, _ = env.step({"agent_0": a, "agent_2": WAIT})
    assert rew == {"agent_0": 1.0, "agent_2": 1.0}
    assert term == {"agent_0": True, "agent_2": True}


def test_truncation_at_max_steps():
    env = make_env(kitchen_episode(max_steps=4))
    env.reset()
    for t in range(1, 5):
        _, rew, term, trunc, _ = env.step(dict.fromkeys(NAMES, WAIT))
        assert rew == dict.fromkeys(NAMES, 0.0)
        assert term == dict.fromkeys(NAMES, False)
        assert trunc == dict.fromkeys(NAMES, t == 4), t
    assert env.agents == [] and env.success_step is None
    # success on the last allowed step is a termination, not a truncation
    env = make_env(kitchen_episode(max_steps=len(PLAN)))
    env.reset()
    for a in PLAN:
        _, rew, term, trunc, _ = env.step({"agent_0": a, "agent_1": WAIT, "agent_2": WAIT})
    assert rew == dict.fromkeys(NAMES, 1.0)
    assert term == dict.fromkeys(NAMES, True) and trunc == dict.fromkeys(NAMES, False)


def test_missing_action_for_active_agent_raises():
    env = make_env(kitchen_episode())
    env.reset()
    with pytest.raises(EmtpError, match="no action for active agent agent_2"):
        env.step({"agent_0": WAIT, "agent_1": WAIT})


def test_reset_restores_the_start():
    env = make_env(kitchen_episode())
    first, _ = env.reset()
    for t, a in enumerate(PLAN[:5]):
        env.step(
            {"agent_0": a, "agent_1": STOP, "agent_2": WAIT}
            if t == 0
            else {"agent_0": a, "agent_2": 5 + 2}
        )
    again, _ = env.reset()
    assert env.agents == NAMES
    for n in NAMES:
        for key in first[n]:
            assert np.array_equal(first[n][key], again[n][key]), (n, key)


# -------------------------------------------------------------------------- make_env inputs
def test_make_env_takes_an_id_with_a_split_or_a_loaded_row(tmp_path):
    from split_fixture import build_split

    split_dir = build_split(tmp_path / "data")
    by_id = make_env("heat-bread", split=split_dir)
    frame = emtp_bench.load(tmp_path / "data", "test_unseen", "episodes")
    assert frame.attrs["split_dir"] == str(split_dir)
    by_row = make_env(frame.iloc[0], communication=False)
    by_dict = make_env(frame.to_dict("records")[0], split=split_dir, action_space="subgoal")
    for env in (by_id, by_row, by_dict):
        assert env.episode.episode_id == "heat-bread"
        obs, _ = env.reset()
        assert obs["agent_0"]["pose"].tolist() == [0, 0, 0]
    assert by_dict.n_actions > by_id.n_actions  # the sub-goal moves
    _api_test(by_row.episode, communication=True)


def test_make_env_input_errors_are_one_clear_line(tmp_path):
    from split_fixture import build_split

    split_dir = build_split(tmp_path / "data")
    frame = emtp_bench.load(tmp_path / "data", "test_unseen", "episodes")
    edited = frame.iloc[0].copy()
    edited["max_steps"] = 3
    cases = [
        (("heat-bread",), {}, "episode id 'heat-bread' needs split= the split directory"),
        (("heat-bred",), {"split": split_dir}, "Did you mean 'heat-bread'"),
        (("heat-bread",), {"split": tmp_path}, "a split directory holding episodes.parquet"),
        ((frame,), {}, "got a table of 1 episodes; pass one row, e.g. frame.iloc\\[0\\]"),
        ((frame.to_dict("records")[0],), {}, "does not say which split it came from"),
        ((edited,), {}, "the row's max_steps 3 differs from episode 'heat-bread'"),
        ((42,), {}, "an EpisodeSpec, an episode id with split=DIR, or a row .* got int"),
        ((kitchen_episode(),), {"split": split_dir}, "split= is for an episode id or row"),
    ]
    for args, kwargs, message in cases:
        with pytest.raises(EmtpError, match=message) as caught:
            make_env(*args, **kwargs)
        assert "\n" not in str(caught.value)


def test_the_examples_of_docs_environment_run(tmp_path_factory, capsys):
    import re
    from pathlib import Path

    from tiny_build import tiny_build

    dataset, _ = tiny_build(tmp_path_factory)
    text = (Path(__file__).parents[1] / "docs" / "environment.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks and '"out/default"' in blocks[0]
    for n, code in enumerate(blocks):  # each example as written, on the tiny build
        code = code.replace('"out/default', f'"{dataset}')
        exec(compile(code, f"environment.md example {n + 1}", "exec"), {})
        if n == 0:
            printed = capsys.readouterr().out
            assert printed.startswith("step ") and "0 agent_0 at (i=" in printed


def test_kept_observation_parts_equal_fresh_ones_along_a_rollout():
    # masks, visibility and the goal check are kept while the object facts stay the same;
    # a fresh environment put into the same state must observe exactly the same
    ep = episode(sc.kitchen(), [(5, 4, 0), (1, 4, 0), (4, 3, 0)], max_steps=300)
    env = make_env(ep)
    obs, _ = env.reset()
    rng = np.random.default_rng(3)
    for _ in range(300):
        fresh = make_env(ep)
        fresh.reset()
        fresh.world_state = env.world_state
        fresh._results = list(env._results)
        for idx, name in enumerate(NAMES):
            if name in obs:
                again = fresh._observe(idx)
                for key in ("pose", "visible", "action_mask"):
                    assert np.array_equal(obs[name][key], again[key]), key
                    assert obs[name][key].dtype == again[key].dtype
                plain = visible_mask(env.world, env.world_state, idx).astype(np.int8)
                assert np.array_equal(obs[name]["visible"], plain)
        assert env._goal_holds() == HEAT_APPLE.holds(env.world, env.world_state)
        actions = {}
        for name in env.agents:
            mask = obs[name]["action_mask"].copy()
            mask[STOP] = 0
            actions[name] = int(rng.choice(np.flatnonzero(mask)))
        obs, *_ = env.step(actions)
        if not env.agents:
            obs, _ = env.reset()


@given(st.text(max_size=300))
def test_printable_message_drops_what_the_plain_filter_drops(text):
    from emtp_bench.sim.env import MESSAGE_CHARSET, MESSAGE_LENGTH, printable_message

    plain = "".join(ch for ch in text if ch in MESSAGE_CHARSET)[:MESSAGE_LENGTH]
    assert printable_message(text) == plain


@given(
    st.dictionaries(
        st.sampled_from(NAMES), st.text(string.printable, min_size=1, max_size=40), max_size=3
    ),
    st.sampled_from(NAMES),
)
def test_inbox_text_is_the_json_of_the_others_messages(inbox, name):
    env = make_env(kitchen_episode(), communication=True)
    env.reset()
    env._inbox = inbox
    others = {n: m for n, m in inbox.items() if n != name}
    assert env._messages_for(name) == json.dumps(others, ensure_ascii=True, sort_keys=True)
