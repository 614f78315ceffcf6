"""``python -m skillweave``: the ``skillweave`` console script (:func:`skillweave.cli.main`)."""

from skillweave.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
