"""SIGINT and SIGTERM as exceptions (standard library only: the command line installs these first).

:mod:`ntrailer.io` holds them back while a file is being written; :func:`report` prints the one line
that says a signal ended the run, wherever it is caught (a command body, the entry point, a second
signal while a file is written)."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

__all__ = ["install", "held", "seen", "report", "reported", "Terminated", "INTERRUPTED", "TERMINATED"]

INTERRUPTED = "interrupted; no output was written"
TERMINATED = "terminated; no output was written"

_SEEN: list[int] = []
#: Set when the line has been printed in this run (:func:`install` starts a run), so that the entry point,
#: which sees the exit status a command body's report produced, does not print it again.
_REPORTED: list[bool] = []


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that the same clean-up runs.

    Examples
    --------
    >>> issubclass(Terminated, KeyboardInterrupt)
    True
    """


@contextlib.contextmanager
def held():
    """Block SIGINT and SIGTERM for the block (the main thread and every thread it starts meanwhile), then
    let a pending one in: for imports of libraries that start threads and install handlers of their own
    (jaxlib crashes with SIGSEGV when SIGTERM lands inside its import). Outside the main thread, a no-op.

    Examples
    --------
    >>> with held():
    ...     import json
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a signal that arrived meanwhile is delivered now


def seen() -> list[int]:
    """The SIGINT / SIGTERM this process has received since :func:`install`."""
    return _SEEN


def install() -> None:
    """Ctrl-C raises KeyboardInterrupt and SIGTERM :class:`Terminated`; both are noted. A run starts."""
    _REPORTED.clear()

    def on_signal(signum, frame):
        _SEEN.append(signum)
        raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)


def report(signum: int, *, raw: bool = False, kept: str | None = None) -> int:
    """Print ``error: interrupted; no output was written`` (``terminated`` for SIGTERM) and note it; ``kept``
    replaces "no output was written" where the run keeps what it has done (a sweep's store, which resumes).

    Parameters
    ----------
    signum : int
        The signal that ended the run.
    raw : bool, optional
        Write to file descriptor 2 directly (inside a signal handler, just before ``os._exit``), not
        through ``sys.stderr``.
    kept : str, optional
        What was kept, said instead of "no output was written".

    Returns
    -------
    int
        The exit status, ``128 + signum`` (130 for Ctrl-C, 143 for SIGTERM).

    Examples
    --------
    >>> import contextlib, io
    >>> with contextlib.redirect_stderr(io.StringIO()) as err:
    ...     code = report(signal.SIGTERM)
    >>> code, err.getvalue(), reported()
    (143, 'error: terminated; no output was written\\n', True)
    >>> _REPORTED.clear()
    """
    _REPORTED.append(True)
    line = f"error: {TERMINATED if signum == signal.SIGTERM else INTERRUPTED}\n"
    if kept is not None:
        line = f"error: {'terminated' if signum == signal.SIGTERM else 'interrupted'}; {kept}\n"
    if raw:
        os.write(2, line.encode())
    else:
        sys.stderr.write(line)
        sys.stderr.flush()
    return 128 + signum


def reported() -> bool:
    """Whether :func:`report` has printed its line since :func:`install`.

    Returns
    -------
    bool

    Examples
    --------
    >>> _REPORTED.clear(); reported()      # as when a run starts (:func:`install`)
    False
    """
    return bool(_REPORTED)
