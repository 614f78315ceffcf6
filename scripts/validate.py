"""Monte-Carlo validation of a certificate: N rollouts (default 10,000) of the certified strategy
in the Rust batch simulator, x0 uniform in X0 and noise in the bound (``--noise``: i.i.d. uniform,
held or switching corners, or adversarial). Counts DFA acceptance, task violations (a collision,
a DFA run departing from the certified one, or no acceptance) and robots outside the certified
padded sets (per leg and step). Exit status 0 iff neither a violation nor a robot outside a set.

Usage: ``python scripts/validate.py CERT [--rollouts 10000] [--seed 0] [--noise iid]
[--tube certified|search] [--skills DIR|goto]``,
or ``--verify TASK [--scenario paper ...]`` to verify first and validate the certificate.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from skillweave.cli_support import run_command
from skillweave.verification import DEFAULT_SAMPLES, Certificate, Document, validate, verify


def main() -> int:
    """Entry point: :func:`validate_main` with the CLI's error reporting and exit statuses."""
    return run_command("validate.py", validate_main)


def validate_main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("cert", nargs="?", help="certificate JSON")
    p.add_argument("--rollouts", type=int, default=10_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--noise", default="iid", choices=["iid", "corners", "switching", "adversarial", "none"]
    )
    p.add_argument(
        "--tube",
        default="certified",
        choices=["certified", "search"],
        help="the sets measured: the certified ones or the search's own (re-run from its seeds)",
    )
    p.add_argument("--skills", default=None, help="folder of skills or 'goto'")
    p.add_argument("--verify", default=None, help="verify this task first (name or LTL)")
    p.add_argument("--scenario", default=None, help="default: paper, or the certificate's")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES)
    p.add_argument("--eps", type=float, default=0.03)
    p.add_argument("--search", default="paper")
    p.add_argument("--out", type=Path, default=None, help="write the certificate here")
    a = p.parse_args()
    if a.verify is not None:
        doc = verify(
            a.scenario or "paper",
            a.verify,
            samples=a.samples,
            eps=a.eps,
            search=a.search,
            skills=a.skills,
            seed=a.seed,
        )
        if a.out is not None:
            doc.save(a.out)
    elif a.cert is not None:
        doc = Document.load(a.cert)
    else:
        p.error("give a certificate or --verify TASK")
    if not isinstance(doc, Certificate):
        print(doc.summary())
        return 1
    t0 = time.monotonic()
    stats = validate(
        doc,
        rollouts=a.rollouts,
        seed=a.seed,
        scenario=a.scenario,
        skills=a.skills,
        noise=a.noise,
        tube=a.tube,
    )
    record = stats.to_dict()
    record.pop("trajectories", None)
    record["seconds"] = round(time.monotonic() - t0, 3)
    print(json.dumps(record, indent=2))
    print(
        f"{stats.robots} rollouts: {stats.violations} violations, {stats.outside_sets} "
        f"outside a certified set -> {'OK' if stats.ok else 'FAILED'}"
    )
    return 0 if stats.ok else 1


if __name__ == "__main__":
    sys.exit(main())
