"""The ``ntrailer`` command line (Typer). Every command is a call of the public API plus formatting.

``common`` holds the app and what the commands share; ``run`` the commands that integrate the
convoy; ``analysis`` those that compute the theory's answers. A new command goes in one of those
two; it parses, calls the library and formats, nothing more.

:func:`main` installs the signal handlers before anything heavy is imported, so that Ctrl-C or
SIGTERM at any moment (even while a library is importing) ends with one line and exit 130 / 143.
"""

from __future__ import annotations

import sys

__all__ = ["app", "main", "parse_floats", "run_guarded", "ProgressBar", "show_progress"]


def __getattr__(name: str):
    if name in __all__ and name != "main":
        from . import analysis, run  # noqa: F401  (registers the commands: running ones first)
        from . import common

        return getattr(common, name)
    raise AttributeError(name)


def main(argv: list[str] | None = None) -> None:  # console-script entry point
    """Run the command line with ``argv`` (default ``sys.argv[1:]``) and exit with its status."""
    from . import common

    common.install_signal_handlers()
    code = 0
    try:
        import click

        from . import analysis, run  # noqa: F401

        rv = common.app(args=argv, standalone_mode=False)
        code = rv if isinstance(rv, int) else 0
    except click.exceptions.Exit as exc:
        code = exc.exit_code
    except click.exceptions.Abort as exc:  # click turns Ctrl-C outside a command body into Abort
        code = _interrupted(exc.__cause__)
    except click.ClickException as exc:
        exc.show()
        code = exc.exit_code
    except KeyboardInterrupt as exc:
        code = _interrupted(exc)
    except Exception:
        if not common.signals_seen():
            raise
        code = _interrupted(None)
    sys.exit(code)


def _interrupted(exc: BaseException | None) -> int:
    import signal

    from . import common
    from ..io import Terminated

    term = isinstance(exc, Terminated) or (exc is None and common.signals_seen()[:1] == [signal.SIGTERM])
    sys.stderr.write(f"error: {common.TERMINATED if term else common.INTERRUPTED}\n")
    return 143 if term else 130
