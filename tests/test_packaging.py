"""What an install without extras can do: ``skillweave check`` and ``skillweave verify`` run with
torch, stable-baselines3 and matplotlib absent (an import blocker stands in for an environment
without them) and import none of them; ``verify --out`` then writes its documents and says that
it skipped the figures. The extras named by the CLI's error messages exist in ``pyproject.toml``
and hold the module they are named for."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

from skillweave.cli_support import EXTRAS

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
BLOCKED = ("torch", "stable_baselines3", "matplotlib")

BLOCKER = textwrap.dedent(
    f"""
    import importlib.abc, json, sys

    BLOCKED = {BLOCKED!r}

    class Absent(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
            return None

    sys.meta_path.insert(0, Absent())
    from skillweave.cli import main

    rc = main(sys.argv[1:])
    loaded = sorted(m for m in sys.modules if m.split(".")[0] in BLOCKED)
    print(json.dumps({{"rc": rc, "loaded": loaded}}), file=sys.stderr)
    """
)


def run_blocked(*args: str) -> tuple[int, list[str], str, str]:
    """``skillweave ARGS`` with the optional modules absent: exit status, the blocked modules
    that were imported anyway, stdout and stderr."""
    r = subprocess.run(
        [sys.executable, "-c", BLOCKER, *args], capture_output=True, text=True, timeout=300
    )
    report = json.loads(r.stderr.strip().splitlines()[-1])
    return int(report["rc"]), list(report["loaded"]), r.stdout, r.stderr


def test_check_and_verify_need_no_torch_sb3_or_matplotlib(tmp_path: Path) -> None:
    out = tmp_path / "run"
    rc, loaded, stdout, stderr = run_blocked(
        "verify", "--task", "sec5", "--samples", "2000", "--quiet", "--out", str(out)
    )
    assert rc == 0, stderr[-2000:]
    assert loaded == []
    assert "figures skipped: matplotlib is not installed" in stderr
    assert (out / "certificate.json").is_file() and not list(out.glob("*.png"))
    rc, loaded, stdout, stderr = run_blocked("check", str(out / "certificate.json"))
    assert rc == 0, stderr[-2000:]
    assert loaded == [] and "certificate checks" in stdout
    rc, loaded, stdout, stderr = run_blocked(
        "validate", str(out / "certificate.json"), "--rollouts", "100", "--format", "json"
    )
    assert rc == 0 and loaded == [] and json.loads(stdout)["ok"] is True, stderr[-2000:]


def test_a_command_that_needs_an_extra_names_it() -> None:
    rc, loaded, stdout, stderr = run_blocked("demo", "--out", "unused")
    assert rc == 2 and loaded == []
    assert "this needs matplotlib" in stderr and "pip install 'skillweave[plots]'" in stderr
    assert "Traceback" not in stderr


def test_the_extras_named_by_the_errors_hold_their_modules() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    runtime = {req.split(">")[0].split(";")[0].strip() for req in project["dependencies"]}
    assert runtime == {"numpy", "gymnasium", "tomli"}
    for module, extra in EXTRAS.items():
        dists = {req.split(">")[0].split("[")[0].strip() for req in extras[extra]}
        assert module.replace("_", "-") in dists, (module, extra)
    dev = " ".join(extras["dev"])
    assert all(name in dev for name in ("train", "plots", "onnx", "batch", "ray"))
