"""``python -m skillweave``: the ``skillweave`` console script (:func:`skillweave.cli.main`)."""

from skillweave.cli import main

raise SystemExit(main())
