"""Install the project's Python dependencies (runtime and dev extras) into the running interpreter.

Reads them from ``pyproject.toml`` so that the list is written once. Used by ``make`` before the
extension module is built with ``maturin develop``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]


def expand(project: dict, extra: str) -> list[str]:
    """The requirements of ``extra``, with its references to the project's own extras
    (``skillweave[train,plots]``) replaced by their requirements (the package itself is not
    installed from a registry: ``maturin develop`` builds it)."""
    name = project["name"]
    reqs: list[str] = []
    for req in project["optional-dependencies"][extra]:
        if req.startswith(f"{name}["):
            for inner in req[len(name) + 1 : req.index("]")].split(","):
                reqs += [r for r in expand(project, inner.strip()) if r not in reqs]
        elif req not in reqs:
            reqs.append(req)
    return reqs


def main() -> int:
    meta = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    project = meta["project"]
    reqs = list(project["dependencies"]) + expand(project, "dev")
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", *reqs]
    print("installing:", " ".join(reqs), flush=True)
    return subprocess.call(cmd)


if __name__ == "__main__":
    raise SystemExit(main())
