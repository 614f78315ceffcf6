"""Shim for ``python -m skillweave.paper.reproduce`` (the code lives in the package, which must be
importable: ``make develop`` installs it)."""

from skillweave.paper.reproduce import main

if __name__ == "__main__":
    raise SystemExit(main())
