"""The project's one exception type.

Every bad input raises :class:`NTrailerError` (a :class:`ValueError`) with a message that names
the field, the value received and what is allowed (DESIGN.md, style rule 4), and carries them as
attributes ``field``, ``value`` and ``allowed`` for front-ends (the explorer shows the message next
to its field). The CLI turns it into ``error: ...`` on standard error and exit status 2.
"""

from __future__ import annotations

__all__ = ["NTrailerError", "field_error"]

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
