"""Shim for ``python -m skillweave.paper.table1`` (the code lives in the package, which must be
importable: ``make develop`` installs it)."""

from skillweave.paper.table1 import main

if __name__ == "__main__":
    raise SystemExit(main())
