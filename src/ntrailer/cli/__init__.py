"""The ``ntrailer`` command line (Typer). Every command is a call of the public API plus formatting.

``common`` holds the app and what the commands share; ``run`` the commands that integrate the
convoy; ``plan`` the planner's; ``analysis`` those that compute the theory's answers. A new command
goes in one of those; it parses, calls the library and formats, nothing more.

:func:`main` installs the signal handlers before anything heavy is imported, so that Ctrl-C or
SIGTERM at any moment (even while a library is importing) ends with one line and exit 130 / 143.
"""

from __future__ import annotations

import os
import sys

__all__ = ["app", "main", "parse_floats", "run_guarded", "ProgressBar", "show_progress"]


def __getattr__(name: str):
    if name in __all__ and name != "main":
        from . import run, plan, control, analysis  # noqa: F401, I001  (registers the commands: running ones first)
        from . import common

        return getattr(common, name)
    raise AttributeError(name)


def main(argv: list[str] | None = None) -> None:  # console-script entry point
    """Run the command line with ``argv`` (default ``sys.argv[1:]``) and exit with its status."""
    from .. import interrupts as signals

    signals.install()
    code = 0
    try:
        from . import run, plan, control, analysis, common  # noqa: F401, I001  (the order --help lists the commands in)

        rv = common.app(args=argv, standalone_mode=False)
        code = rv if isinstance(rv, int) else 0
        if code == 130 and not signals.reported():  # Typer turned an interrupt outside a command body into 130
            code = _interrupted(None)
    except KeyboardInterrupt as exc:
        code = _interrupted(exc)
    except Exception as exc:
        # Typer carries its own copy of click, so its exceptions are recognised by what they are:
        # Exit (an exit code), usage errors (show() prints click's message), Abort (an interrupt)
        kind = type(exc).__name__
        if isinstance(exc.__cause__, KeyboardInterrupt):  # Typer's Exit(130) and click's Abort wrap an interrupt
            code = _interrupted(exc.__cause__)
        elif kind == "Exit" and hasattr(exc, "exit_code"):
            code = exc.exit_code
        elif hasattr(exc, "show") and hasattr(exc, "exit_code"):  # a usage error: one line, as every error
            ctx = getattr(exc, "ctx", None)
            where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
            message = exc.format_message() if hasattr(exc, "format_message") else str(exc)
            sys.stderr.write(f"error: {' '.join(message.split())}{where}\n")
            code = exc.exit_code
        elif kind == "Abort" or signals.seen():  # a signal inside a library's import can surface as another error
            code = _interrupted(None)
        else:
            raise
    if signals.reported():  # a signal ended the run, its line printed and every output cleaned up: skip the
        # interpreter's teardown, where native libraries' threads (XLA's) may crash on the way out and turn 143 into 139
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def _interrupted(exc: BaseException | None) -> int:
    import signal

    from .. import interrupts as signals

    term = isinstance(exc, signals.Terminated) or (exc is None and signals.seen()[:1] == [signal.SIGTERM])
    return signals.report(signal.SIGTERM if term else signal.SIGINT)
