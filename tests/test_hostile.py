"""Hostile and careless input (issue: limits before allocation, Ctrl-C everywhere, reading files):
each input of the issue's table ends, in a subprocess under a 2 GB address-space limit, with a
typed error (or, for Ctrl-C, ``KeyboardInterrupt``) — never a signal, an abort or a hang."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = ROOT / "rust_core" / "scenarios" / "corridor.toml"
CERT = ROOT / "rust_core" / "tests" / "data" / "fuzz" / "certificate.json"
LIMIT_AS = 2 << 30

PRELUDE = f"""
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({LIMIT_AS}, {LIMIT_AS}))
import skillweave._core as c
CORRIDOR = {str(CORRIDOR)!r}
CERT = {str(CERT)!r}
"""


def run_limited(body: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Runs ``body`` after the prelude (2 GB address space); the last line it prints is checked."""
    return subprocess.run(
        [sys.executable, "-c", PRELUDE + textwrap.dedent(body)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "RAYON_NUM_THREADS": "2"},
    )


def expect_error(body: str, error: str, needle: str) -> None:
    """``body`` raises ``error`` whose message holds ``needle``; the child exits 0 after it."""
    code = f"""
try:
{textwrap.indent(textwrap.dedent(body), "    ")}
except c.{error} as e:
    print("TYPED", type(e).__name__, e)
else:
    print("NO ERROR")
"""
    r = run_limited(code)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("TYPED") and needle in last, (last, r.stderr[-2000:])


GOTO = """
sc = c.Scenario.load(CORRIDOR)
skills = [c.ComposeSkill.go_to(sc, r) for r in ("a", "b")]
v = c.Verifier(sc, skills)
"""


def test_samples_over_the_memory_budget_are_refused_before_allocating() -> None:
    expect_error(
        GOTO + "v.verify('a_then_b', samples=10_000_000_000)",
        "LimitError",
        "samples = 10000000000 is over the limit",
    )


def test_horizon_over_its_limit_is_refused() -> None:
    expect_error(
        GOTO + "v.verify('a_then_b', samples=100, horizon=1_000_000_000)",
        "LimitError",
        "horizon = 1000000000",
    )


def test_rollouts_over_the_memory_budget_are_refused() -> None:
    expect_error(
        """
sc = c.Scenario.load(CORRIDOR)
skills = [c.ComposeSkill.go_to(sc, r) for r in ("a", "b")]
c.rollout_certificate(open(CERT).read(), sc, skills, robots=10**12)
""",
        "LimitError",
        "rollouts = 1000000000000",
    )


def test_num_envs_over_the_memory_budget_is_refused() -> None:
    expect_error(
        "import envs.reach_core as rc\nrc.build_reach_core('paper', 'l1', 10**12, None, None, "
        "True, None, 10)",
        "LimitError",
        "num_envs = 1000000000000",
    )


@pytest.mark.parametrize(
    "formula",
    [
        " & ".join(f"F p{i}" for i in range(14)),
        " & ".join(f"F p{i}" for i in range(20)),
        "F(" + " | ".join(f"p{i}" for i in range(20)) + ")",
    ],
)
def test_automaton_blow_up_is_refused_early(formula: str) -> None:
    expect_error(
        f"""
import time
t = time.perf_counter()
try:
    c.to_dfa({formula!r})
finally:
    print("seconds", time.perf_counter() - t)
""",
        "LimitError",
        "automaton construction work",
    )


def test_many_vertices_and_a_large_scenario_file_are_refused(tmp_path: Path) -> None:
    # 30,000 vertices: over the vertex limit (validation itself is linear).
    import math

    pts = ", ".join(
        f"[{2.5 + 0.5 * math.cos(2 * math.pi * k / 30000):.12f}, "
        f"{2.0 + 0.5 * math.sin(2 * math.pi * k / 30000):.12f}]"
        for k in range(30000)
    )
    text = CORRIDOR.read_text()
    many = tmp_path / "vertices.toml"
    many.write_text(text.replace("rect = [2.0, 3.0, 1.4, 2.6]", f"polygon = [{pts}]", 1))
    expect_error(f"c.Scenario.load({str(many)!r})", "ScenarioError", "vertices")
    # 10^6 regions (57 MB): refused by the file-size cap before parsing.
    big = tmp_path / "regions.toml"
    with big.open("w") as f:
        f.write(text)
        for i in range(10**6):
            f.write(f'[[regions]]\nname = "r{i}"\nkind = "goal"\n')
    expect_error(f"c.Scenario.load({str(big)!r})", "ScenarioError", "larger than the limit")


def test_devices_fifos_and_symlinks_to_devices_are_not_read(tmp_path: Path) -> None:
    expect_error("c.Scenario.load('/dev/zero')", "ScenarioError", "not a regular file")
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    expect_error(f"c.Scenario.load({str(fifo)!r})", "ScenarioError", "a FIFO")
    link = tmp_path / "skill.safetensors"
    link.symlink_to("/dev/zero")
    expect_error(f"c.load_skill({str(link)!r})", "SkillError", "character device")
    expect_error(f"c.read_input({str(fifo)!r}, 'certificate')", "InputFileError", "a FIFO")
    expect_error("c.read_input('/dev/zero', 'automaton')", "InputFileError", "device")


def test_flat_chains_parse_and_only_nesting_depth_counts() -> None:
    r = run_limited(
        """
f = c.parse(" & ".join(["a"] * 257))
print(c.to_dfa(f).num_states == c.to_dfa("a").num_states)
try:
    c.parse("(" * 300 + "a" + ")" * 300)
except c.FormulaError as e:
    print("deep", e)
"""
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "True" and "nests deeper than 256" in lines[1], r.stdout


def test_far_rectangle_is_not_collinear() -> None:
    r = run_limited(
        """
text = open(CORRIDOR).read()
text = text.replace("xmax = 6.0", "xmax = 1e12").replace(
    "rect = [0.2, 0.8, 3.2, 3.8]",
    "polygon = [[5e11, 3.0], [500000000001.0, 3.0], [500000000001.0, 3.5], [5e11, 3.5]]",
)
sc = c.Scenario.from_toml(text)
print("ok", [r.name for r in sc.regions])
"""
    )
    assert r.returncode == 0 and r.stdout.startswith("ok"), (r.stdout, r.stderr[-1500:])


def interrupt_after_ready(body: str, wait: float = 0.7) -> tuple[int, str, float]:
    """Starts ``body`` (which prints ``ready`` just before the long call), sends SIGINT by pid
    after ``wait`` seconds; returns (exit code, stdout, seconds from the signal to the exit)."""
    code = (
        PRELUDE
        + textwrap.dedent(body).replace("READY", "print('ready', flush=True)")
        + "\nprint('finished')\n"
    )
    wrapped = (
        "try:\n"
        + textwrap.indent(code, "    ")
        + "\nexcept KeyboardInterrupt:\n    print('interrupted', flush=True)\n    sys.exit(3)\n"
    )
    p = subprocess.Popen(
        [sys.executable, "-c", wrapped],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "RAYON_NUM_THREADS": "2"},
    )
    assert p.stdout is not None
    line = p.stdout.readline()
    assert line.strip() == "ready", (line, p.stderr.read() if p.stderr else "")
    time.sleep(wait)
    t = time.perf_counter()
    os.kill(p.pid, signal.SIGINT)
    try:
        out, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        raise
    return p.returncode, out + err[-1500:], time.perf_counter() - t


def test_ctrl_c_stops_automaton_construction() -> None:
    rc, out, dt = interrupt_after_ready(
        """
c.set_limits(max_dfa_work=10**15)
f = " & ".join(f"F p{i}" for i in range(18))
READY
c.to_dfa(f)
"""
    )
    assert rc == 3 and "interrupted" in out and "finished" not in out, out
    assert dt < 5, dt


def test_ctrl_c_stops_verify_without_a_progress_callback() -> None:
    # A robot that cannot move (u1_max = 0) never reaches `a`: the leg runs to the horizon bound,
    # far longer than the wait, however fast the machine (a reaching leg can finish first).
    rc, out, dt = interrupt_after_ready(
        """
text = open(CORRIDOR).read().replace("u1_max = 0.22", "u1_max = 0.0")
assert "u1_max = 0.0" in text
sc = c.Scenario.from_toml(text)
v = c.Verifier(sc, [c.ComposeSkill.go_to(sc, r) for r in ("a", "b")])
READY
v.verify('a_then_b', samples=400_000, horizon=100_000, eps=1e-6)
"""
    )
    assert rc == 3 and "interrupted" in out and "finished" not in out, out
    assert dt < 5, dt


def test_ctrl_c_stops_validation_rollouts() -> None:
    rc, out, dt = interrupt_after_ready(
        """
sc = c.Scenario.load(CORRIDOR)
skills = [c.ComposeSkill.go_to(sc, r) for r in ("a", "b")]
cert = open(CERT).read()
READY
for _ in range(1000):
    c.rollout_certificate(cert, sc, skills, robots=2_000_000, noise="adversarial")
"""
    )
    assert rc == 3 and "interrupted" in out and "finished" not in out, out
    assert dt < 5, dt


def test_a_verifier_shared_by_threads() -> None:
    r = run_limited(
        GOTO
        + """
import json, threading
out, errors = [], []
def work():
    try:
        out.append(v.verify('a_then_b', samples=2000, eps=0.01, horizon=30))
    except Exception as e:
        errors.append(repr(e))
ts = [threading.Thread(target=work) for _ in range(4)]
[t.start() for t in ts]
[t.join() for t in ts]
docs = out
legs = {
    json.dumps([{k: x for k, x in leg.items() if k != "timings"} for leg in d["strategy"]])
    for d in docs
}
print(len(out), len(legs), all(d["verified"] for d in docs), errors)
"""
    )
    assert r.returncode == 0 and r.stdout.strip() == "4 1 True []", (r.stdout, r.stderr[-1500:])


def test_envs_one_action_shape_rule_reset_first_and_options_type() -> None:
    import gymnasium as gym
    import numpy as np
    from gymnasium.error import ResetNeeded

    import envs  # noqa: F401  (registers the envs)
    from envs.unicycle_reach import UnicycleReachEnv
    from envs.unicycle_task import UnicycleTaskEnv
    from envs.vector import UnicycleReachVectorEnv
    from skillweave import ShapeError

    single = [UnicycleReachEnv(), UnicycleTaskEnv()]
    for env in single:
        with pytest.raises(ResetNeeded):
            env.step(np.zeros(2))
        with pytest.raises(TypeError, match="reset options must be a dict"):
            env.reset(options="sec5")  # type: ignore[arg-type]
        env.reset(seed=1)
        for bad in (0.5, [0.5], np.zeros((1, 2)), np.zeros(3)):
            with pytest.raises(ShapeError, match=r"shape \(2,\)"):
                env.step(bad)
        env.step(np.zeros(2))
    vec = UnicycleReachVectorEnv(num_envs=3)
    with pytest.raises(ResetNeeded):
        vec.step(np.zeros((3, 2)))
    vec.reset(seed=0)
    for bad in (0.5, np.zeros(2), np.zeros((1, 2)), np.zeros((3, 1))):
        with pytest.raises(ShapeError, match=r"shape \(3, 2\)"):
            vec.step(bad)
    vec.step(np.zeros((3, 2)))
    for n in (2.5, "3", True):
        with pytest.raises(TypeError, match="num_envs must be a positive int"):
            UnicycleReachVectorEnv(num_envs=n)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="at least 1"):
        UnicycleReachVectorEnv(num_envs=0)
    with pytest.raises(TypeError):
        gym.make_vec(
            "skillweave/UnicycleReach-v0", num_envs=2.5, vectorization_mode="vector_entry_point"
        )


def test_envs_pickle_and_deep_copy_continue_from_the_same_state() -> None:
    import copy
    import pickle

    import numpy as np

    from envs.unicycle_reach import UnicycleReachEnv
    from envs.unicycle_task import UnicycleTaskEnv
    from envs.vector import UnicycleReachVectorEnv

    for make, action in (
        (lambda: UnicycleReachEnv(noise=False), np.array([0.3, -0.2])),
        (lambda: UnicycleTaskEnv(noise=False), np.array([0.3, -0.2])),
        (lambda: UnicycleReachVectorEnv(num_envs=2, noise=False), np.full((2, 2), 0.05)),
    ):
        env = make()
        assert type(pickle.loads(pickle.dumps(env))) is type(env)
        env.reset(seed=4)
        env.step(action)
        twins = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
        expected = env.step(action)[0]
        for twin in twins:
            np.testing.assert_allclose(twin.step(action)[0], expected, rtol=0, atol=1e-12)


def test_negative_rollouts_are_refused_by_the_cli(capsys: pytest.CaptureFixture[str]) -> None:
    from skillweave.cli import main

    with pytest.raises(SystemExit) as e:
        main(["verify", "--task", "F l1", "--rollouts", "-5"])
    assert e.value.code == 2
    assert "--rollouts: must be at least 0, got -5" in capsys.readouterr().err
    args = [str(CERT), "--scenario", str(CORRIDOR), "--skills", "goto", "--rollouts", "-5"]
    assert main(["validate", *args]) == 2
    assert "rollouts = -5" in capsys.readouterr().err


def test_formula_and_dfa_pickle_and_copy() -> None:
    import copy
    import pickle

    import skillweave._core as c

    f = c.parse("F l1 & (!l4 U l2)")
    assert pickle.loads(pickle.dumps(f)) == f and copy.deepcopy(f) == f
    d = c.to_dfa(f)
    e = pickle.loads(pickle.dumps(d))
    assert copy.deepcopy(d) is d
    assert (e.num_states, e.initial, e.accepting, e.propositions) == (
        d.num_states,
        d.initial,
        d.accepting,
        d.propositions,
    )
    labels = [set(), {"l1"}, {"l2"}, {"l4"}, {"l1", "l2"}, {"l2", "l4"}]
    for q in d.states:
        assert [e.step(q, x) for x in labels] == [d.step(q, x) for x in labels]
    with pytest.raises(TypeError, match="pruned"):
        pickle.dumps(d.prune([set(), {"l1"}]))
    sc = c.Scenario.builtin("paper")
    for twin in (pickle.loads(pickle.dumps(sc)), copy.deepcopy(sc)):
        assert twin.hash == sc.hash
    skill = c.load_skill(str(ROOT / "agents" / "skills" / "paper" / "l1.safetensors"))
    for twin in (pickle.loads(pickle.dumps(skill)), copy.deepcopy(skill)):
        assert twin.to_bytes() == skill.to_bytes()


def test_a_skill_toward_an_obstacle_is_refused() -> None:
    import skillweave._core as c

    sc = c.Scenario.load(str(CORRIDOR))
    with pytest.raises(c.VerificationError, match="obstacle"):
        c.ComposeSkill.go_to(sc, "o")


def test_labels_naming_unknown_propositions_are_refused() -> None:
    import skillweave._core as c

    known = ["l1", "l2", "l4"]
    with pytest.raises(c.FormulaError, match=r"realisable\[1\] names unknown proposition \"l9\""):
        c.to_dfa("F l1", realisable=[set(), {"l9"}], propositions=known)
    d = c.to_dfa("F l1", propositions=known)
    assert d.step(d.initial, {"l2"}) == d.initial  # a known region the formula does not read
    with pytest.raises(c.FormulaError, match='label names unknown proposition "l9"'):
        d.step(d.initial, {"l9"})
    with pytest.raises(c.FormulaError, match=r"word\[0\] names unknown proposition \"x\""):
        d.accepts([{"x"}])


def test_ctrl_c_stops_training_leaving_no_skill_file(tmp_path: Path) -> None:
    out = tmp_path / "train"
    code = (
        "import signal, sys, runpy\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        f"sys.argv = ['train', '--scenario', 'paper', '--out', {str(out)!r}, "
        "'--steps', '10000000', '--skills', 'l1']\n"
        "try:\n"
        "    runpy.run_module('agents.train', run_name='__main__')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
    )
    p = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "RAYON_NUM_THREADS": "2"},
    )
    deadline = time.monotonic() + 120
    while not out.exists() and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.2)
    time.sleep(3)  # into the training loop
    t = time.perf_counter()
    os.kill(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 3 and "interrupted" in stdout, (p.returncode, stderr[-1500:])
    assert time.perf_counter() - t < 10
    assert not list(out.glob("*.safetensors")), list(out.iterdir())


def test_a_certificate_asking_for_too_many_samples_is_refused_before_the_rerun() -> None:
    expect_error(
        """
import json
doc = json.loads(open(CERT).read())
doc["parameters"]["samples"] = 10**10
sc = c.Scenario.load(CORRIDOR)
skills = [c.ComposeSkill.go_to(sc, r) for r in ("a", "b")]
c.check_certificate(json.dumps(doc), sc, skills)
""",
        "LimitError",
        "samples = 10000000000",
    )


def test_cli_max_memory_lowers_the_budget() -> None:
    argv = ["--max-memory", "1M", "verify", "--scenario", str(CORRIDOR), "--task", "a_then_b"]
    argv += ["--skills", "goto", "--samples", "100000", "--quiet"]
    r = subprocess.run(
        [sys.executable, "-m", "skillweave.cli", *argv],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == 2 and "LimitError: samples = 100000" in r.stderr, r.stderr[-1500:]
    assert "max_memory 1.0 MiB" in r.stderr
