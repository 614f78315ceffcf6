"""Shim for ``python -m skillweave.paper.layout_study`` (the code lives in the package,
which must be importable: ``make develop`` installs it)."""

from skillweave.paper.layout_study import main

if __name__ == "__main__":
    raise SystemExit(main())
