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

__all__ = ["read_csv_columns", "read_bytes", "parse_number", "parse_floats", "read_toml", "check_keys", "real", "integer",
           "moderate", "element", "physical_memory", "SIZE_LIMITS", "SCALE", "FROM_ONE"]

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
        The field, for error messages (elements are named as :func:`~ntrailer.parsing.element` names them).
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


#: The scales a float can square and multiply without overflow or underflow: ``abs(v)`` in ``[1/SCALE, SCALE]`` (or 0).
SCALE = 1e100


def moderate(field: str, value: Any, allowed: str = "a finite real number", *, lower: bool = True,
             scale: float = SCALE) -> float:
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
    scale : float
        The bound (default :data:`SCALE`; a plan, whose forces grow as speed^2 / radius, uses a smaller one).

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
    if abs(v) > scale:
        raise field_error(field, value, f"of magnitude at most {scale:g} (its squares and products must fit in a "
                          "float: rescale the units)")
    if lower and v != 0 and abs(v) < 1 / scale:
        raise field_error(field, value, f"0 or of magnitude in [{1 / scale:g}, {scale:g}] (its squares and products "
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


#: The largest file of each kind the package reads (checked before reading: a scenario or a sweep spec is a few
#: kB, a schedule or waypoints file a few MB; bounded so that ``/dev/zero`` or a wrong file cannot exhaust memory).
SIZE_LIMITS = {"toml": 1 << 20, "csv": 50 << 20}


def physical_memory() -> int:
    """This machine's memory in bytes (8 GiB where the system does not say).

    Returns
    -------
    int

    Examples
    --------
    >>> physical_memory() > 0
    True
    """
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


def _size(n: int) -> str:
    return f"{n / 2**20:.3g} MB" if n >= 2**20 else f"{n / 2**10:.3g} kB" if n >= 2**10 else f"{n} bytes"


def read_bytes(path: str | os.PathLike[str], field: str, limit: int, kind: str = "file") -> bytes:
    """The bytes of a regular file no larger than ``limit``, checked before reading (and while reading: a
    file that grows past the limit is refused too).

    Parameters
    ----------
    path : str or os.PathLike
    field : str
        The name errors call the file by.
    limit : int
        The most bytes allowed.
    kind : str
        What the file should be, for messages ("a TOML file").

    Returns
    -------
    bytes

    Raises
    ------
    NTrailerError
        Missing, a folder, not a regular file (a device, a pipe), larger than ``limit``, or unreadable.

    Examples
    --------
    >>> read_bytes("/dev/zero", "schedule", 1 << 20)
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `schedule` file '/dev/zero' is not a regular file (a device, a pipe or a socket); expected file
    """
    import stat

    where = f"`{field}` file {str(path)!r}"
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise NTrailerError(f"{where} does not exist", field=field, value=str(path)) from None
    except OSError as exc:
        raise NTrailerError(f"{where} cannot be read ({exc.strerror})", field=field, value=str(path)) from None
    if stat.S_ISDIR(st.st_mode):
        raise NTrailerError(f"{where} is a folder, not {kind}", field=field, value=str(path))
    if not stat.S_ISREG(st.st_mode):
        raise NTrailerError(f"{where} is not a regular file (a device, a pipe or a socket); expected {kind}",
                            field=field, value=str(path))
    if st.st_size > limit:
        raise NTrailerError(f"{where} is {_size(st.st_size)}; the limit is {_size(limit)}", field=field,
                            value=str(path), allowed=f"at most {_size(limit)}")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise NTrailerError(f"{where} cannot be read ({exc.strerror})", field=field, value=str(path)) from None
    if len(raw) > limit:
        raise NTrailerError(f"{where} grew past the limit of {_size(limit)} while being read", field=field,
                            value=str(path), allowed=f"at most {_size(limit)}")
    return raw


def read_toml(path: str | os.PathLike[str], label: str) -> dict:
    """The parsed file; a missing file, a folder, a device, a file over ``SIZE_LIMITS``, a binary or
    non-UTF-8 file or bad TOML is an :class:`~ntrailer.errors.NTrailerError` naming ``label``.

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
        When the file does not exist, is a folder or not a regular file, is larger than the limit, cannot be
        read, is not UTF-8 or is not valid TOML; ``field`` is the label.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = f.write_text("[run]\\nt_final = 5.0\\n")
    >>> read_toml(f, "`config`")
    {'run': {'t_final': 5.0}}
    """
    field = label.strip("`")
    where = f"{label} file {str(path)!r}"
    raw = read_bytes(path, field, SIZE_LIMITS["toml"], "a TOML file")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise NTrailerError(f"{where} is not a UTF-8 text file (byte {exc.start} cannot be decoded); "
                            "expected TOML", field=field, value=str(path)) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise NTrailerError(f"{where} is not valid TOML: {exc}", field=field, value=str(path)) from None
    except ValueError as exc:  # Python's bound on integer literals (more than 4300 digits), and the like
        raise NTrailerError(f"{where} holds a value TOML cannot read: {str(exc)[:120]}", field=field,
                            value=str(path)) from None


def read_csv_columns(path: str | os.PathLike[str], columns: tuple[str, ...], *, field: str) -> dict[str, list[float]]:
    """The named numeric ``columns`` of a CSV file with a header row (other columns ignored, blank rows skipped).

    The file is at most ``SIZE_LIMITS["csv"]``, UTF-8 (a byte-order mark is allowed); every error
    names the file's line and the column.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    columns : tuple of str
        The columns wanted, each a finite number in every row.
    field : str
        The name errors call the file by.

    Returns
    -------
    dict of list of float

    Raises
    ------
    NTrailerError
        The file cannot be read, is too large, binary or not UTF-8, is empty, lacks a column or names one
        twice, or has a cell that is not a finite number (its line and column named).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "p.csv"
    >>> _ = f.write_text("x,y,note\\n0,1,a\\n\\n2,3,b\\n")
    >>> read_csv_columns(f, ("x", "y"), field="waypoints")
    {'x': [0.0, 2.0], 'y': [1.0, 3.0]}
    """
    import csv
    from array import array

    where = f"`{field}` file {str(path)!r}"
    raw = read_bytes(path, field, SIZE_LIMITS["csv"], "a CSV file")
    nul = raw.find(b"\0")
    if nul >= 0:
        raise NTrailerError(f"{where} is a binary file (a NUL byte at byte {nul}); expected CSV text", field=field,
                            value=str(path))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise NTrailerError(f"{where}, line {line}: byte {exc.start} is not UTF-8 text; save the file as UTF-8",
                            field=field, value=str(path)) from None
    del raw
    named = ",".join(columns)
    reader = csv.reader(text.splitlines(), strict=True)
    try:
        header = next(reader, None)
    except csv.Error as exc:
        raise NTrailerError(f"{where}, line 1: {exc}", field=field, value=str(path)) from None
    if not header:
        raise NTrailerError(f"{where} is empty; it needs a header row {named}", field=field, value=str(path))
    header = [h.strip() for h in header]
    missing = [c for c in columns if c not in header]
    if missing:
        raise NTrailerError(f"{where} lacks column(s) {missing}; its header is {header} and must name "
                            f"{', '.join(columns)}", field=field, value=str(path), allowed=f"columns {named}")
    twice = [c for c in columns if header.count(c) > 1]
    if twice:
        raise NTrailerError(f"{where} names column {twice[0]!r} twice in its header {header}", field=field,
                            value=str(path))
    index = {c: header.index(c) for c in columns}
    out = {c: array("d") for c in columns}  # 8 bytes a value, not a Python float each
    try:
        for row in reader:
            if not any(cell.strip() for cell in row):
                continue
            for c, j in index.items():
                cell = row[j].strip() if j < len(row) else ""
                try:
                    if "_" in cell:  # float() reads 1_0 as 10
                        raise ValueError
                    value = float(cell)
                except ValueError:
                    raise NTrailerError(f"{where}, line {reader.line_num}, column {c!r} (column {j + 1}): "
                                        f"{cell[:40]!r} is not a number", field=field, value=cell[:40]) from None
                if not math.isfinite(value):
                    raise NTrailerError(f"{where}, line {reader.line_num}, column {c!r} (column {j + 1}): {cell!r} is "
                                        "not a finite number", field=field, value=cell)
                out[c].append(value)
    except csv.Error as exc:
        raise NTrailerError(f"{where}, line {reader.line_num}: {exc}", field=field, value=str(path)) from None
    return {c: v.tolist() for c, v in out.items()}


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
        raise field_error(table, data, "a table of keys and values (a TOML table, or a JSON object)")
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise NTrailerError(f"unknown key(s) {unknown} in [{table}]; allowed keys: {list(allowed)}",
                            field=f"{table}.{unknown[0]}", value=unknown[0], allowed=str(list(allowed)))
    return dict(data)
