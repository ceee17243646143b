"""The project's one exception type.

Every bad input raises :class:`NTrailerError` (a :class:`ValueError`) with a message that names
the field, the value received and what is allowed (DESIGN.md, style rule 4), and carries them as
attributes ``field``, ``value`` and ``allowed`` for front-ends (the explorer shows the message next
to its field). The CLI turns it into ``error: ...`` on standard error and exit status 2.
"""

from __future__ import annotations

__all__ = ["NTrailerError", "IntegrationError", "field_error"]

_UNSET = object()


class NTrailerError(ValueError):
    """Bad input: the message names the field, the value received and what is allowed.

    Parameters
    ----------
    message : str
        The whole message, naming the field (in backticks), the value and what is allowed.
    field, value, allowed : optional
        The same, as attributes for front-ends (the explorer shows the message next to ``field``).

    Examples
    --------
    >>> e = NTrailerError("`ell` must be > 0; got -1.0", field="ell", value=-1.0, allowed="> 0")
    >>> e.field, e.value, e.allowed
    ('ell', -1.0, '> 0')
    """

    def __init__(self, message: str, *, field: str | None = None, value: object = _UNSET,
                 allowed: str | None = None) -> None:
        """The message, and the field, the value received and what is allowed as attributes."""
        super().__init__(message)
        self.field = field
        self.value = None if value is _UNSET else value
        self.allowed = allowed


def field_error(field: str, got: object, allowed: str, hint: str = "") -> NTrailerError:
    """Build an :class:`NTrailerError` in the project's one message format.

    Parameters
    ----------
    field : str
        The field's name (a key, a flag's name, ``mass[2]``).
    got : object
        The value received.
    allowed : str
        What is allowed, in words.
    hint : str
        How to fix it, appended as a sentence (optional).

    Returns
    -------
    NTrailerError

    Examples
    --------
    >>> str(field_error("ell", -1.0, "> 0 (rod length)"))
    '`ell` must be > 0 (rod length); got -1.0'
    """
    shown = repr(got)
    if len(shown) > 80:
        shown = shown[:60] + f"... ({len(shown)} characters)"
    msg = f"`{field}` must be {allowed}; got {shown}"
    if hint:
        msg += f". {hint}"
    return NTrailerError(msg, field=field, value=got, allowed=allowed)


class IntegrationError(NTrailerError):
    """An integration that could not go on: the state became non-finite, or the engine spent its step
    budget. Raised by every engine's run loop (:class:`ntrailer.engines.base.Engine`); the CLI shows it
    as one ``error:`` line, exit status 2, and writes nothing.

    Parameters
    ----------
    message : str
        What happened, when, and a hint.
    time : float
        The time the integration reached.
    component : str, optional
        The state's worst component (the largest or the first non-finite one), e.g. ``"u"``.

    Examples
    --------
    >>> e = IntegrationError("the state became non-finite at t = 0.31", time=0.31, component="u")
    >>> isinstance(e, NTrailerError), e.time, e.component
    (True, 0.31, 'u')
    """

    def __init__(self, message: str, *, time: float, component: str | None = None, field: str | None = None,
                 value: object = _UNSET, allowed: str | None = None) -> None:
        """The message, the time reached and the worst component as attributes."""
        super().__init__(message, field=field, value=value, allowed=allowed)
        self.time = time
        self.component = component
