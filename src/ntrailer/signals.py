"""SIGINT and SIGTERM as exceptions (standard library only: the command line installs these first).

:mod:`ntrailer.io` holds them back while a file is being written; the CLI reports them in one line."""

from __future__ import annotations

import signal

__all__ = ["install", "seen", "Terminated"]

_SEEN: list[int] = []
#: Set once the one "interrupted" line has been printed (so that it is printed exactly once).
REPORTED: list[bool] = []


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that the same clean-up runs.

    Examples
    --------
    >>> issubclass(Terminated, KeyboardInterrupt)
    True
    """


def seen() -> list[int]:
    """The SIGINT / SIGTERM this process has received since :func:`install`."""
    return _SEEN


def install() -> None:
    """Ctrl-C raises KeyboardInterrupt and SIGTERM :class:`Terminated`; both are noted."""

    def on_signal(signum, frame):
        _SEEN.append(signum)
        raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
