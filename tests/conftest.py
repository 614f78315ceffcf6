"""Test-session setup shared by every test file.

A run started in the background by a non-interactive shell (as a CI runner may be) inherits an
ignored SIGINT, and exec keeps ignored signals: the interpreters the Ctrl-C tests start would
then never install Python's KeyboardInterrupt handler. Handled (not ignored) signals are reset to
their default on exec, so giving this process Python's own handler back gives every child the
default disposition.

The Python processes the tests start (scripts, examples, ``python -c`` children) import the
packages of this checkout: ``PYTHONPATH`` starts with its root (no script edits its import path)."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config: pytest.Config) -> None:
    rest = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT), *rest])
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
