"""Test-session setup shared by every test file.

A run started in the background by a non-interactive shell (as a CI runner may be) inherits an
ignored SIGINT, and exec keeps ignored signals: the interpreters the Ctrl-C tests start would
then never install Python's KeyboardInterrupt handler. Handled (not ignored) signals are reset to
their default on exec, so giving this process Python's own handler back gives every child the
default disposition."""

from __future__ import annotations

import signal

import pytest


def pytest_configure(config: pytest.Config) -> None:
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
