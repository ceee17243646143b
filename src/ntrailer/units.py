"""Units that follow the vehicle: one table of the quantities a user sees, in each unit system.

The model is unit-free (spec §1): a vehicle's numbers may be in any consistent units, and a result is then
in the same ones -- its figures, its text and its JSON name the base quantities (``length / time``). A vehicle in
SI (every preset of :mod:`ntrailer.presets`, or ``units = "SI"`` in a vehicle file) says m, m/s, N, J and s
instead. Every SI string here is also a valid UDUNITS-2 unit, so the same string serves a figure's label and a
NetCDF file (CF conventions: ncview, Panoply, cf-xarray read it). A unit-free NetCDF variable is a scaled,
dimensionless number to CF (``units = "1"``); its attribute ``quantity`` keeps the base quantities' words.

:data:`QUANTITIES` is the one table; :func:`unit` reads it; :func:`system_of` finds a dataset's or vehicle's
system.
"""

from __future__ import annotations

from typing import Any

from .errors import field_error

__all__ = ["SYSTEMS", "UNIT_FREE", "SI", "QUANTITIES", "unit", "axis", "spoken", "shown", "netcdf_attrs", "check_system",
           "system_of"]

#: The unit-free system (the model's own): results in the base quantities' words.
UNIT_FREE = "unit-free"
#: The International System: kg, m, s and what they make (N, J, W).
SI = "SI"
#: The unit systems a vehicle may state.
SYSTEMS = (UNIT_FREE, SI)

#: Every quantity a user sees: ``name: (unit-free words, SI unit)``; each SI unit is UDUNITS-2 syntax.
QUANTITIES: dict[str, tuple[str, str]] = {
    "length": ("length", "m"),
    "time": ("time", "s"),
    "mass": ("mass", "kg"),
    "speed": ("length / time", "m/s"),
    "acceleration": ("length / time^2", "m/s^2"),
    "angle": ("rad", "rad"),
    "angular_rate": ("rad / time", "rad/s"),
    "angular_acceleration": ("rad / time^2", "rad/s^2"),
    "force": ("mass length / time^2", "N"),
    "torque": ("mass length^2 / time^2", "N m"),
    "energy": ("mass length^2 / time^2", "J"),
    "power": ("mass length^2 / time^3", "W"),
    "inertia": ("mass length^2", "kg m^2"),
    "curvature": ("1 / length", "1/m"),
    "damping": ("mass / time", "N s/m"),
    "dimensionless": ("1", "1"),
}


def check_system(system: Any, *, where: str = "units") -> str:
    """``system`` if it is one of :data:`SYSTEMS`, else a clear error naming ``where``.

    Parameters
    ----------
    system : str
    where : str
        The field's name in the message.

    Returns
    -------
    str

    Raises
    ------
    NTrailerError
        Anything but ``"unit-free"`` or ``"SI"``.

    Examples
    --------
    >>> check_system("SI")
    'SI'
    >>> check_system("imperial")
    Traceback (most recent call last):
    ...
    ntrailer.errors.NTrailerError: `units` must be one of 'unit-free', 'SI'; got 'imperial'
    """
    if not isinstance(system, str) or system not in SYSTEMS:
        raise field_error(where, system, "one of " + ", ".join(repr(s) for s in SYSTEMS))
    return system


def unit(quantity: str, system: str = UNIT_FREE) -> str:
    """The unit of ``quantity`` (a key of :data:`QUANTITIES`) in ``system``: words when unit-free, the SI unit
    (UDUNITS-2 syntax) in SI.

    Parameters
    ----------
    quantity : str
    system : str
        One of :data:`SYSTEMS`.

    Returns
    -------
    str

    Examples
    --------
    >>> unit("speed"), unit("speed", "SI"), unit("energy", "SI")
    ('length / time', 'm/s', 'J')
    """
    free, si = QUANTITIES[quantity]
    return si if check_system(system) == SI else free


def axis(text: str, quantity: str, system: str = UNIT_FREE) -> str:
    """A figure's axis label: ``text`` and the unit of ``quantity`` in brackets (unit-free lengths and times say
    "length units", "time units").

    Parameters
    ----------
    text : str
    quantity : str
    system : str

    Returns
    -------
    str

    Examples
    --------
    >>> axis("x", "length"), axis("x", "length", "SI"), axis("F", "force", "SI"), axis("u", "speed")
    ('x (length units)', 'x (m)', 'F (N)', 'u (length / time)')
    """
    return f"{text} ({spoken(quantity, system)})"


def spoken(quantity: str, system: str = UNIT_FREE) -> str:
    """A unit in running text: the SI unit, or the unit-free words (a base quantity as "length units").

    Parameters
    ----------
    quantity : str
    system : str

    Returns
    -------
    str

    Examples
    --------
    >>> f"11.1 {spoken('time')}", f"11.1 {spoken('time', 'SI')}", spoken("force")
    ('11.1 time units', '11.1 s', 'mass length / time^2')
    """
    words = unit(quantity, system)
    return words + " units" if system == UNIT_FREE and quantity in ("length", "time", "mass") else words


def shown(attrs: Any) -> str:
    """The unit to show for a NetCDF variable with attributes ``attrs``: its ``quantity`` (a unit-free variable's
    words) or its ``units``; "" where it has neither.

    Parameters
    ----------
    attrs : mapping

    Returns
    -------
    str

    Examples
    --------
    >>> shown(netcdf_attrs("speed")), shown(netcdf_attrs("speed", "SI")), shown({})
    ('length / time', 'm/s', '')
    """
    return str(attrs.get("quantity", attrs.get("units", "")))


def netcdf_attrs(quantity: str, system: str = UNIT_FREE) -> dict[str, str]:
    """A NetCDF variable's unit attributes: ``units`` valid to UDUNITS-2 (CF conventions) in either system, and
    for a unit-free dimensional quantity ``quantity``, the base quantities' words (its ``units`` is then ``"1"``,
    a scaled number).

    Parameters
    ----------
    quantity : str
    system : str

    Returns
    -------
    dict

    Examples
    --------
    >>> netcdf_attrs("speed"), netcdf_attrs("speed", "SI"), netcdf_attrs("angle")
    ({'units': '1', 'quantity': 'length / time'}, {'units': 'm/s'}, {'units': 'rad'})
    """
    free, si = QUANTITIES[quantity]
    if check_system(system) == SI or free in ("rad", "1"):
        return {"units": si}
    return {"units": "1", "quantity": free}


def system_of(thing: Any) -> str:
    """The unit system of a vehicle (its ``units``), a Trajectory (its ``unit_system`` attribute) or a mapping of
    attributes; unit-free where none is stated.

    Parameters
    ----------
    thing : Vehicle, xarray.Dataset, mapping or None

    Returns
    -------
    str

    Examples
    --------
    >>> system_of({"unit_system": "SI"}), system_of(None)
    ('SI', 'unit-free')
    """
    if thing is None:
        return UNIT_FREE
    stated = getattr(thing, "units", None)
    if isinstance(stated, str) and stated in SYSTEMS:
        return stated
    attrs = getattr(thing, "attrs", thing)
    try:
        stated = attrs.get("unit_system", UNIT_FREE)
    except AttributeError:
        return UNIT_FREE
    return stated if stated in SYSTEMS else UNIT_FREE
