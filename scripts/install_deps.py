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


def main() -> int:
    meta = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    project = meta["project"]
    reqs = list(project["dependencies"]) + list(project["optional-dependencies"]["dev"])
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", *reqs]
    print("installing:", " ".join(reqs), flush=True)
    return subprocess.call(cmd)


if __name__ == "__main__":
    raise SystemExit(main())
