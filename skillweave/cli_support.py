"""The conventions every ``skillweave`` subcommand shares, written once: the exit statuses, the
``--format text|json`` output, and how an error reaches the user.

* Exit status (:class:`ExitStatus`): 0 the command did what was asked and the answer is
  positive; 1 a negative answer (not verified, the certificate does not check, violations); 2
  an error (bad input, an unreadable file, an OS error, a missing optional dependency).
* ``--format json`` (:class:`OutputFormat`): stdout holds one JSON object and nothing else
  (``command``, ``status`` of ``ok`` / ``negative`` / ``error``, ``exit`` and the command's own
  fields); the prose goes to stderr. ``--format text`` (default): prose on stdout.
* Errors: ``error: skillweave COMMAND: Type: message`` on stderr, followed by its causes
  (``caused by: ...``); no traceback. A missing optional dependency names the extra that brings
  it (``pip install 'skillweave[plots]'``).

:mod:`skillweave.cli`, :mod:`skillweave.batch.command`, :mod:`skillweave.interop_cli`,
:mod:`skillweave.train_cli` and the scripts use :func:`run_command`.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from collections.abc import Callable, Iterator
from enum import Enum, IntEnum
from typing import Any, TextIO

from skillweave._core import SkillweaveError


class ExitStatus(IntEnum):
    """The exit status of every subcommand."""

    OK = 0
    NEGATIVE = 1
    ERROR = 2

    @property
    def word(self) -> str:
        """``ok``, ``negative`` or ``error`` (the JSON ``status``)."""
        return self.name.lower()


class OutputFormat(str, Enum):
    """What a subcommand writes on stdout."""

    TEXT = "text"
    JSON = "json"


EXTRAS = {
    "matplotlib": "plots",
    "torch": "train",
    "stable_baselines3": "train",
    "safetensors": "train",
    "tqdm": "train",
    "onnx": "onnx",
    "onnxruntime": "onnx",
    "ray": "ray",
    "pyarrow": "batch",
}
"""Optional top-level modules -> the extra of ``pyproject.toml`` that installs them."""


def _expected_errors() -> tuple[type[BaseException], ...]:
    """The exceptions a subcommand reports as ``error: ...`` (exit 2) instead of a traceback:
    the core's typed errors (every Python-side error class derives from them or ``ValueError``
    subclasses below), OS errors and undecodable text, an integer too large for the core, and a
    missing optional dependency."""
    from agents.manifest import ManifestError
    from agents.skill_gate import InteropError

    return (
        SkillweaveError,
        OSError,
        UnicodeDecodeError,
        OverflowError,
        InteropError,
        ManifestError,
        ModuleNotFoundError,
    )


def error_text(command: str, error: BaseException) -> str:
    """``error: skillweave COMMAND: Type: message`` and one ``caused by:`` line per cause."""
    if isinstance(error, ModuleNotFoundError) and error.name is not None:
        top = error.name.split(".")[0]
        if top in EXTRAS:
            return (
                f"error: skillweave {command}: this needs {top}, which is not installed "
                f"(pip install 'skillweave[{EXTRAS[top]}]')"
            )
    lines = [f"error: skillweave {command}: {type(error).__name__}: {error}"]
    seen = {id(error)}
    cause = error.__cause__ or (None if error.__suppress_context__ else error.__context__)
    while cause is not None and id(cause) not in seen:
        seen.add(id(cause))
        lines.append(f"  caused by: {type(cause).__name__}: {cause}")
        cause = cause.__cause__ or (None if cause.__suppress_context__ else cause.__context__)
    return "\n".join(lines)


def add_format_option(parser: argparse.ArgumentParser) -> None:
    """``--format text|json`` on a subcommand's parser."""
    parser.add_argument(
        "--format",
        default=OutputFormat.TEXT.value,
        choices=[f.value for f in OutputFormat],
        help="text: prose on stdout (default); json: one JSON object alone on stdout, the prose "
        "on stderr",
    )


def output_format(a: argparse.Namespace) -> OutputFormat:
    """The :class:`OutputFormat` of parsed arguments (``dfa``'s drawing kinds are text)."""
    return OutputFormat.JSON if getattr(a, "format", None) == "json" else OutputFormat.TEXT


def emit_json(stream: TextIO, command: str, status: ExitStatus, fields: dict[str, Any]) -> None:
    """The JSON object of one run of ``command`` on ``stream``."""
    doc = {"command": command, "status": status.word, "exit": int(status), **fields}
    stream.write(json.dumps(doc, indent=2, default=str) + "\n")
    stream.flush()


@contextlib.contextmanager
def _prose_to_stderr(fmt: OutputFormat) -> Iterator[None]:
    if fmt is OutputFormat.JSON:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    else:
        yield


def run_command(
    command: str,
    body: Callable[[], int],
    fmt: OutputFormat = OutputFormat.TEXT,
    result: dict[str, Any] | None = None,
) -> int:
    """Runs ``body`` (a subcommand returning its exit status) with the conventions above:
    prose to stderr under JSON, then the JSON object (``result``: the command's fields, filled by
    ``body``); an expected error is reported (:func:`error_text`) with exit 2."""
    stdout = sys.stdout
    fields = {} if result is None else result
    try:
        with _prose_to_stderr(fmt):
            status = ExitStatus(min(int(body()), int(ExitStatus.ERROR)))
    except _expected_errors() as e:
        print(error_text(command, e), file=sys.stderr)
        if fmt is OutputFormat.JSON:
            emit_json(
                stdout,
                command,
                ExitStatus.ERROR,
                {"error": {"type": type(e).__name__, "message": str(e)}},
            )
        return int(ExitStatus.ERROR)
    if fmt is OutputFormat.JSON:
        emit_json(stdout, command, status, fields)
    return int(status)
