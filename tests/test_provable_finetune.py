"""PPO fine-tuning of provable skills (``agents/provable_finetune.py``): a tiny-budget run from the
shipped provable l1 writes a loadable skill of the same layout and normalisation whose weights
moved, deterministic for its seed; the regulariser alone lowers DeepZ's term; the starting net is
the PPO actor; bad options and files are refused by name."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.numpy import load_file

import skillweave
from agents.provable import deepz_relaxation_error
from agents.provable_finetune import (
    AnchorLeg,
    FinetuneConfig,
    FrozenStats,
    anchor_states,
    finetune_provable_skill,
    read_starting_net,
)
from agents.train import main as train_main
from skillweave._core import Scenario

REPO = Path(__file__).resolve().parents[1]
START = REPO / "agents" / "skills" / "provable" / "l1.safetensors"
TINY = FinetuneConfig(
    steps=512,
    n_envs=8,
    n_steps=32,
    batch_size=128,
    n_epochs=2,
    critic_warmup=0.5,
    reg_steps=2,
    reg_batch=128,
    anchor_rollouts=32,
    anchor_steps=30,
    hard_fraction=0.0,
    seed=5,
)


@pytest.fixture(scope="module")
def paper():
    return Scenario.builtin("paper")


def test_a_tiny_finetune_writes_a_deterministic_skill_whose_weights_moved(paper, tmp_path):
    a, b = tmp_path / "a.safetensors", tmp_path / "b.safetensors"
    fit = finetune_provable_skill(paper, "l1", START, a, TINY, eval_states=20)
    finetune_provable_skill(paper, "l1", START, b, TINY, eval_states=0)
    ta, tb, t0 = load_file(str(a)), load_file(str(b)), load_file(str(START))
    assert ta.keys() == tb.keys() == t0.keys()
    assert all(np.array_equal(ta[k], tb[k]) for k in ta), "same seed, same weights"
    moved = max(float(np.abs(ta[k] - t0[k]).max()) for k in ta)
    assert moved > 1e-5 and moved == pytest.approx(fit["max_weight_change"], abs=1e-7)
    skill = skillweave.load_skill(a, paper.hash)
    start = skillweave.load_skill(START, paper.hash)
    assert skill.layer_sizes == [6, 40, 40, 2] and skill.activation == "relu"
    assert skill.action_kind == "clip" and skill.goal == "l1"
    # The normalisation is the starting file's, fixed.
    assert skill.metadata["observation"] == start.metadata["observation"]
    training = skill.metadata["training"]
    assert training["algorithm"] == "provable_ppo_finetune"
    assert training["finetune"]["seed"] == 5 and training["fit"]["start"] == START.name
    assert 0.0 <= fit["success_rate"] <= 1.0 and fit["steps"] >= TINY.steps
    # Another seed, other weights.
    c = tmp_path / "c.safetensors"
    finetune_provable_skill(paper, "l1", START, c, replace(TINY, seed=6), eval_states=0)
    tc = load_file(str(c))
    assert any(not np.array_equal(ta[k], tc[k]) for k in ta)


def test_the_regulariser_alone_lowers_the_deepz_term(paper, tmp_path):
    # PPO's learning rate 0 and no anchor: only the DeepZ steps move the actor.
    cfg = replace(
        TINY,
        learning_rate=0.0,
        anchor_weight=0.0,
        reg_steps=40,
        deepz_weight=5.0,
        reg_learning_rate=3e-3,
        critic_warmup=0.0,
    )
    out = tmp_path / "r.safetensors"
    finetune_provable_skill(paper, "l1", START, out, cfg, eval_states=0)
    net0 = read_starting_net(START, paper, "l1")
    net1 = read_starting_net(out, paper, "l1")
    states, _ = anchor_states(paper, "l1", net0, replace(TINY, anchor_perturb=0.0))
    from agents.provable import observe, observe_jacobian

    gens = torch.from_numpy(
        (observe_jacobian(states, net0.goal_xy) / net0.std[None, :, None] * 0.1).astype(np.float32)
    )
    obs = torch.from_numpy(net0.normalised(observe(states, net0.goal_xy)).astype(np.float32))

    def term(net):
        layers = []
        for w, b in zip(net.weights, net.biases, strict=True):
            lin = torch.nn.Linear(w.shape[1], w.shape[0])
            with torch.no_grad():
                lin.weight.copy_(torch.from_numpy(w))
                lin.bias.copy_(torch.from_numpy(b))
            layers.append(lin)
        with torch.no_grad():
            return float(deepz_relaxation_error(layers, obs, gens).mean())

    assert len(states) > 100
    assert term(net1) < 0.8 * term(net0)


def test_the_starting_net_is_the_ppo_actor_and_the_stats_stay_fixed(paper, tmp_path):
    # With learning rate 0 and no regulariser step the written skill is the starting file.
    out = tmp_path / "same.safetensors"
    cfg = replace(TINY, learning_rate=0.0, reg_steps=0, critic_warmup=0.0)
    fit = finetune_provable_skill(paper, "l1", START, out, cfg, eval_states=0)
    t0, t1 = load_file(str(START)), load_file(str(out))
    assert all(np.array_equal(t0[k], t1[k]) for k in t0) and fit["max_weight_change"] == 0.0
    stats = FrozenStats(np.zeros(6), np.ones(6))
    stats.update(np.full((4, 6), 3.0))
    assert np.array_equal(stats.mean, np.zeros(6)) and np.array_equal(stats.var, np.ones(6))
    assert np.array_equal(stats.copy().var, stats.var)


def test_anchor_legs_add_their_states_with_their_weight(paper):
    net = read_starting_net(START, paper, "l1")
    base, w0 = anchor_states(paper, "l1", net, TINY)
    xi3 = str(REPO / "agents" / "skills" / "paper" / "l3.safetensors")
    legs = replace(TINY, anchor_legs=(AnchorLeg("sec5", xi3, 7),), leg_weight=3.0)
    states, weights = anchor_states(paper, "l1", net, legs)
    assert np.array_equal(states[: len(base)], base) and np.all(w0 == 1.0)
    extra, we = states[len(base) :], weights[len(base) :]
    assert len(extra) > 0 and np.all(we == 3.0) and len(weights) == len(states)
    # The leg's states start where ξ3 ends from X0 (in l3) and end in l1.
    assert paper.region("l3").contains(*extra[0, :2])
    assert paper.region("l1").contains(*extra[len(extra) // 2 - 1, :2])
    with pytest.raises(ValueError, match="anchor leg 0: 'nowhere'"):
        anchor_states(paper, "l1", net, replace(legs, anchor_legs=(AnchorLeg("nowhere", xi3, 7),)))


def test_the_start_file_and_the_options_are_checked(paper, tmp_path, capsys):
    l2 = REPO / "agents" / "skills" / "paper" / "l2.safetensors"
    with pytest.raises(ValueError, match="goal is 'l2'"):
        read_starting_net(l2, paper, "l1")
    base = ["--scenario", "paper", "--out", str(tmp_path / "o"), "--skills", "l1"]
    cases = {
        "--provable-finetune and --provable-from need --provable": ["--provable-finetune", "10"],
        "needs --provable-finetune": ["--provable", "--provable-from", str(START)],
        "no such file": [
            "--provable",
            "--provable-finetune",
            "10",
            "--provable-from",
            str(tmp_path / "missing.safetensors"),
        ],
        "must be non-negative": ["--provable", "--provable-finetune", "-1"],
    }
    for message, argv in cases.items():
        with pytest.raises(SystemExit) as e:
            train_main([*base, *argv])
        assert e.value.code == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_finetune_option_trains_from_a_file_and_merges_the_manifest(tmp_path, capsys):
    out = tmp_path / "set"
    argv = [
        "--scenario",
        "paper",
        "--out",
        str(out),
        "--provable",
        "--provable-finetune",
        "256",
        "--provable-from",
        str(START),
        "--no-progress",
        "--eval-states",
        "10",
        "--seed",
        "2",
    ]
    assert train_main(argv) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    fit = report["skills"]["l1"]["finetuned"]
    assert fit["steps"] >= 256 and fit["max_weight_change"] > 0
    skill = skillweave.load_skill(out / "l1.safetensors")
    assert skill.metadata["training"]["algorithm"] == "provable_ppo_finetune"
    assert "reach_l1" in (out / "skills.toml").read_text()


def test_skillweave_train_reaches_the_finetune(tmp_path, capsys):
    from skillweave.cli import main as cli_main

    out = tmp_path / "cli"
    argv = ["train", "--out", str(out), "--goals", "l1", "--provable-finetune", "256"]
    argv += ["--provable-from", str(START), "--episodes", "10", "--no-progress", "--seed", "1"]
    assert cli_main(argv) == 0
    text = capsys.readouterr().out
    assert "reach_l1" in text and (out / "table1.md").is_file()
    meta = skillweave.load_skill(out / "l1.safetensors").metadata["training"]
    assert meta["algorithm"] == "provable_ppo_finetune" and meta["finetune"]["steps"] == 256
    assert "--provable-finetune 256" in (out / "skills.toml").read_text()
    # --provable-from alone is refused by name.
    assert cli_main(["train", "--out", str(tmp_path / "x"), "--provable-from", str(START)]) == 2
    assert "--provable-from needs --provable-finetune" in capsys.readouterr().err
