"""The API reference of ``skillweave``, ``envs`` and ``agents``, generated from the docstrings.

Usage: ``python scripts/api_docs.py [--out out/docs]`` (``make docs``; ``make test`` runs it).

Every module of the three packages is documented (found with :mod:`pkgutil`, so that a package's
``__all__`` does not hide its submodules), with pdoc's reStructuredText docstring format. Any
warning (an annotation that does not resolve, a module that fails to import) is an error: the
command exits 1 and names it. Writes ``OUT/index.html`` and one page per module.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
import warnings
from pathlib import Path

PACKAGES = ("skillweave", "envs", "agents")
"""The documented packages."""


def modules(packages: tuple[str, ...] = PACKAGES) -> list[str]:
    """Every module of ``packages`` (the packages first), sorted."""
    names: list[str] = []
    for package in packages:
        mod = importlib.import_module(package)
        names.append(package)
        for info in pkgutil.walk_packages(mod.__path__, prefix=f"{package}."):
            names.append(info.name)
    return sorted(set(names))


def resolve_lazy_names(names: list[str]) -> None:
    """Binds the names a package exports lazily (``__all__`` served by a module ``__getattr__``,
    PEP 562, as ``skillweave.batch`` does) in its namespace, where pdoc looks for members."""
    for name in names:
        mod = importlib.import_module(name)
        for member in getattr(mod, "__all__", ()):
            if member not in vars(mod):
                setattr(mod, member, getattr(mod, member))


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default="out/docs", help="output folder")
    args = p.parse_args(argv)
    import pdoc
    from pdoc.extract import walk_specs

    names = modules()
    resolve_lazy_names(names)
    # pdoc documents a package's submodules itself, except those its ``__all__`` leaves out:
    # name those too, each once.
    specs: list[str] = []
    covered: set[str] = set()
    for name in names:
        if name not in covered:
            specs.append(name)
            covered.update(walk_specs([name]))
    pdoc.render.configure(docformat="restructuredtext")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            pdoc.pdoc(*specs, output_directory=Path(args.out))
        except Warning as w:
            print(f"api docs: {type(w).__name__}: {w}", file=sys.stderr)
            return 1
    print(f"API reference of {len(names)} modules in {Path(args.out) / 'index.html'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
