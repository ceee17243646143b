"""Every value a user typed: numbers with pi-expressions, TOML files, table keys.

Where a new input kind goes: a parser here that returns checked Python values or raises
:class:`~ntrailer.errors.NTrailerError` naming the field; the CLI, the scenario and sweep files
and the explorer all call these.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from typing import Any, Mapping

from .errors import NTrailerError, field_error

__all__ = ["read_csv_columns", "parse_number", "parse_floats", "read_toml", "check_keys", "real", "integer"]

_PI = re.compile(r"([+-]?)(\d+\.?\d*|\.\d+)?\s*\*?\s*pi\s*(?:/\s*(\d+\.?\d*|\.\d+))?")
_ALLOWED_NUMBER = "a number or a multiple of pi such as pi/2 or -3*pi/4"


def parse_number(field: str, text: str) -> float:
    """A finite number: ``"0.25"``, ``"pi"``, ``"-pi/4"``, ``"3*pi/2"``, ``"0.5pi"``.

    Parameters
    ----------
    field : str
        The field, for error messages.
    text : str
        What the user typed.

    Returns
    -------
    float

    Raises
    ------
    NTrailerError
        Not a number or a multiple of pi, or not finite.

    Examples
    --------
    >>> parse_number("alpha[0]", "-pi/2")
    -1.5707963267948966
    >>> parse_number("alpha[0]", "pi/0")
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `alpha[0]` must be a number or a multiple of pi such as pi/2 or -3*pi/4 (a finite value); got 'pi/0'
    """
    s = text.strip()
    try:
        value = float(s)
    except ValueError:
        m = _PI.fullmatch(s)
        if not m:
            raise field_error(field, text, _ALLOWED_NUMBER) from None
        sign = -1.0 if m.group(1) == "-" else 1.0
        coef = float(m.group(2)) if m.group(2) else 1.0
        den = float(m.group(3)) if m.group(3) else 1.0
        value = sign * coef * math.pi / den if den != 0 else math.inf
    if not math.isfinite(value):
        raise field_error(field, text, _ALLOWED_NUMBER + " (a finite value)")
    return value


#: Lists indexed by trailer or hitch (alpha_1..alpha_n, l_1..l_n, b_1..b_n) count from 1 in every message, as
#: the specification numbers them; lists over the bodies B0..Bn (mass, inertia, com, axle loads) from 0.
FROM_ONE = ("alpha", "drawbar", "hitch_offset")


def element(field: str, i: int) -> str:
    """The name of entry ``i`` (0-based position) of list ``field`` in messages: ``alpha[1]`` is alpha_1.

    Parameters
    ----------
    field : str
        The list's name.
    i : int
        The position in the list, from 0.

    Returns
    -------
    str

    Examples
    --------
    >>> element("alpha", 0), element("hitch_offset", 1), element("mass", 0)
    ('alpha[1]', 'hitch_offset[2]', 'mass[0]')
    """
    return f"{field}[{i + 1 if field.split('.')[-1] in FROM_ONE else i}]"


def parse_floats(field: str, text: str | None) -> list[float] | None:
    """``"0.1,0.2"`` -> ``[0.1, 0.2]``, each element by :func:`parse_number` (``None`` stays ``None``).

    Parameters
    ----------
    field : str
        The field, for error messages (elements are named as :func:`element` names them).
    text : str or None
        Comma-separated numbers.

    Returns
    -------
    list of float or None

    Examples
    --------
    >>> parse_floats("alpha", "0.1, pi/4")
    [0.1, 0.7853981633974483]
    """
    if text is None:
        return None
    if text.strip() == "":
        return []
    return [parse_number(element(field, i), part) for i, part in enumerate(text.split(","))]


def real(field: str, value: Any, allowed: str = "a finite real number") -> float:
    """``value`` as a float when it is a finite real number (not a bool), else an error naming ``field``.

    Parameters
    ----------
    field : str
        The field, for the message.
    value : object
    allowed : str
        What the message says is allowed.

    Returns
    -------
    float

    Raises
    ------
    NTrailerError
        A bool, a non-number or a non-finite number.

    Examples
    --------
    >>> real("dt", 0.5)
    0.5
    """
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise field_error(field, value, allowed)
    try:
        v = float(value)
    except OverflowError:  # an int too large for a float
        raise field_error(field, value, allowed) from None
    if not math.isfinite(v):
        raise field_error(field, value, allowed)
    return v


#: The scales a float can square and multiply without overflow or underflow: |v| in [1/SCALE, SCALE] (or 0).
SCALE = 1e100


def moderate(field: str, value: Any, allowed: str = "a finite real number", *, lower: bool = True) -> float:
    """:func:`real`, and zero or of a magnitude in ``[1/SCALE, SCALE]``: an energy, a speed or a force whose
    square (or whose product with another) would overflow or underflow a float is refused up front.

    Parameters
    ----------
    field : str
    value : object
    allowed : str
        What the message says is allowed.
    lower : bool
        Whether tiny magnitudes are refused too (for divisors: masses, lengths, energies); speeds and forces
        check only the upper bound.

    Returns
    -------
    float

    Raises
    ------
    NTrailerError
        As :func:`real`, or a magnitude outside the range (the message says why).

    Examples
    --------
    >>> moderate("energy", 2.0)
    2.0
    >>> moderate("energy", 1e-320)
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `energy` must be 0 or of magnitude in [1e-100, 1e+100] (its squares and products must fit in a float: rescale the units); got 1e-320
    """
    v = real(field, value, allowed)
    if abs(v) > SCALE:
        raise field_error(field, value, f"of magnitude at most {SCALE:g} (its squares and products must fit in a "
                          "float: rescale the units)")
    if lower and v != 0 and abs(v) < 1 / SCALE:
        raise field_error(field, value, f"0 or of magnitude in [{1 / SCALE:g}, {SCALE:g}] (its squares and products "
                          "must fit in a float: rescale the units)")
    return v


def integer(field: str, value: Any, low: int = 0, allowed: str | None = None) -> int:
    """``value`` when it is an integer (not a bool) ``>= low``, else an error naming ``field``.

    Parameters
    ----------
    field : str
        The field, for the message.
    value : object
    low : int
        The least value allowed.
    allowed : str, optional
        What the message says is allowed (default ``"an integer >= low"``).

    Returns
    -------
    int

    Raises
    ------
    NTrailerError
        A bool, a non-integer or an integer below ``low``.

    Examples
    --------
    >>> integer("frames", 25, 1)
    25
    >>> integer("frames", 2.0, 1)
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `frames` must be an integer >= 1; got 2.0
    """
    import numpy as np

    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise field_error(field, value, allowed or f"an integer >= {low}")
    return int(value)


def read_toml(path: str | os.PathLike[str], label: str) -> dict:
    """The parsed file; a missing file, a folder, a binary or non-UTF-8 file or bad TOML is an
    :class:`~ntrailer.errors.NTrailerError` naming ``label``.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.
    label : str
        How messages call it, such as ``'`config`'``.

    Returns
    -------
    dict

    Raises
    ------
    NTrailerError
        When the file does not exist, is a folder, cannot be read, is not UTF-8 or is not valid TOML;
        ``field`` is the label.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = f.write_text("[run]\\nt_final = 5.0\\n")
    >>> read_toml(f, "`config`")
    {'run': {'t_final': 5.0}}
    """
    where = f"{label} file {str(path)!r}"
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise NTrailerError(f"{where} does not exist", field=label.strip("`"), value=str(path)) from None
    except IsADirectoryError:
        raise NTrailerError(f"{where} is a folder, not a TOML file", field=label.strip("`"), value=str(path)) from None
    except OSError as exc:
        raise NTrailerError(f"{where} cannot be read ({exc.strerror})", field=label.strip("`"),
                            value=str(path)) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise NTrailerError(f"{where} is not a UTF-8 text file (byte {exc.start} cannot be decoded); "
                            "expected TOML", field=label.strip("`"), value=str(path)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise NTrailerError(f"{where} is not valid TOML: {exc}", field=label.strip("`"), value=str(path)) from None


def read_csv_columns(path: str | os.PathLike[str], columns: tuple[str, ...], *, field: str) -> dict[str, list[float]]:
    """The named numeric ``columns`` of a CSV file with a header row (other columns ignored, blank rows skipped).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    columns : tuple of str
        The columns wanted, each a number in every row.
    field : str
        The name errors call the file by.

    Returns
    -------
    dict of list of float

    Raises
    ------
    NTrailerError
        The file cannot be read, is empty, lacks a column, or has a cell that is not a number (row and column
        named).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "p.csv"
    >>> _ = f.write_text("x,y,note\\n0,1,a\\n\\n2,3,b\\n")
    >>> read_csv_columns(f, ("x", "y"), field="waypoints")
    {'x': [0.0, 2.0], 'y': [1.0, 3.0]}
    """
    import csv

    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise NTrailerError(f"`{field}` file {str(path)!r} cannot be read ({exc.strerror})", field=field,
                            value=str(path)) from None
    named = ",".join(columns)
    if not rows:
        raise NTrailerError(f"`{field}` file {str(path)!r} is empty; it needs a header row {named}",
                            field=field, value=str(path))
    header = [h.strip() for h in rows[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        raise NTrailerError(f"`{field}` file {str(path)!r} lacks column(s) {missing}; its header is {header} and "
                            f"must name {', '.join(columns)}", field=field, value=str(path), allowed=f"columns {named}")
    out: dict[str, list[float]] = {c: [] for c in columns}
    for r, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        for c in columns:
            j = header.index(c)
            text = row[j].strip() if j < len(row) else ""
            try:
                out[c].append(float(text))
            except ValueError:
                raise NTrailerError(f"`{field}` file {str(path)!r}, row {r}, column {c}: {text!r} is not a number",
                                    field=field, value=text) from None
    return out


def check_keys(table: str, data: Any, allowed: tuple[str, ...]) -> dict[str, Any]:
    """``data`` as a dict when it is a table whose keys are all in ``allowed``; else an error.

    Parameters
    ----------
    table : str
        The table's name, for messages.
    data : mapping
        The table.
    allowed : tuple of str
        Its keys.

    Returns
    -------
    dict

    Raises
    ------
    NTrailerError
        ``data`` is not a table, or has a key not in ``allowed`` (the message lists them).

    Examples
    --------
    >>> check_keys("run", {"t_final": 5.0}, ("t_final", "dt"))
    {'t_final': 5.0}
    """
    if not isinstance(data, Mapping):
        raise field_error(table, data, "a TOML table")
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise NTrailerError(f"unknown key(s) {unknown} in [{table}]; allowed keys: {list(allowed)}",
                            field=f"{table}.{unknown[0]}", value=unknown[0], allowed=str(list(allowed)))
    return dict(data)
