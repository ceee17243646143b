"""Real vehicles with a steered front axle (spec §13), in SI units (kg, m, s, N), with where each number comes from.

Every preset is a :class:`~ntrailer.Vehicle` with a ``wheelbase`` (B0 a car-like tractor), per-body
masses, inertias about the bodies' own centres of mass, centres of mass ahead of each axle, drawbars
and hitch offsets (a fifth wheel ahead of the tractor's rear axle is a negative offset; a tow hitch
behind it a positive one), steering limits, and each body's footprint for the drawings
(:data:`FOOTPRINTS`: how far the body reaches ahead of and behind its axle, and its width).

Where the numbers come from (:data:`SOURCES` says it per preset):

* **Dimensions and masses that a regulation fixes** are the limits of Council Directive 96/53/EC
  (Annex I: a five- or six-axle articulated vehicle of 40 t, 16.50 m long, 2.55 m wide; the
  semitrailer's kingpin at most 12.00 m from its rear) and of its 2015 amendment (EU) 2015/719.
* **The general 2-trailer with a car-like tractor** of the truck-reversing literature has the
  geometry of Ljungqvist, Evestedt, Axehill, Cirillo and Pettersson, "A path planning and
  path-following control framework for a general 2-trailer with a car-like tractor", J. Field
  Robotics 36 (2019) 1345-1377, Table 1: tractor wheelbase 4.62 m, its off-axle hitch 1.66 m behind
  the rear axle, dolly 3.87 m, semitrailer 8.00 m, steering lock 0.73 rad, steering rate 0.8 rad/s.
  That model is kinematic; its masses here are typical values (said so below).
* **Everything else is a typical value, and says so**: a manufacturer's order of magnitude (a 4x2
  tractor's 3.7 m wheelbase, a mid-size car's 2.7 m), and inertias about the centre of mass from the
  uniform box ``J = m (length^2 + width^2) / 12`` of the body's footprint (Housner & Hudson, Applied
  Mechanics: Dynamics, 1959, the rectangular plate). They are meant to be realistic, not a given
  vehicle's data: for a given vehicle, measure or take its data sheet.
"""

from __future__ import annotations

import functools

from dataclasses import dataclass

from . import registry
from .errors import field_error
from .vehicle import Vehicle

__all__ = ["PRESETS", "SOURCES", "FOOTPRINTS", "Footprint", "preset", "box_inertia", "tractor_semitrailer",
           "truck_dolly_semitrailer", "car_caravan", "tugger_train", "general_2trailer"]


def box_inertia(mass: float, length: float, width: float) -> float:
    """``m (length^2 + width^2) / 12``: a uniform rectangular plate's moment of inertia about its centre, kg m^2.

    Parameters
    ----------
    mass : float
        kg.
    length, width : float
        m.

    Returns
    -------
    float

    Examples
    --------
    >>> round(box_inertia(12.0, 3.0, 1.0), 12)
    10.0
    """
    return mass * (length**2 + width**2) / 12.0


@dataclass(frozen=True)
class Footprint:
    """A body's rectangle in its own frame: ``front`` m ahead of its axle, ``rear`` m behind it, ``width`` m wide.

    Parameters
    ----------
    front, rear, width : float
        In metres (spec §14's ``f_i``, ``r_i``, ``w_i``).

    Examples
    --------
    >>> Footprint(1.0, 0.5, 2.0).length
    1.5
    """

    front: float
    rear: float
    width: float

    @property
    def length(self) -> float:
        return self.front + self.rear



def _footprinted(name: str):
    """The preset's rectangles (:data:`FOOTPRINTS`) given to the vehicle it returns, as its ``footprint``."""
    def wrap(make):
        @functools.wraps(make)
        def made() -> Vehicle:
            return make().replace(footprint=[(f.front, f.rear, f.width) for f in FOOTPRINTS[name]])
        return made
    return wrap


@_footprinted("tractor-semitrailer")
def tractor_semitrailer() -> Vehicle:
    """An EU 40 t tractor-semitrailer (16.5 m, 2.55 m wide): a 4x2 tractor and a 13.6 m box semitrailer.

    Tractor: wheelbase 3.7 m, laden share 7,500 kg with its centre of mass 2.5 m ahead of the rear axle,
    the fifth wheel (the hitch) 0.6 m ahead of the rear axle. Semitrailer: 32,500 kg laden (40 t in all,
    Directive 96/53/EC), kingpin 7.7 m ahead of the axle group's centre, the load's centre of mass at the
    box's middle, 2.5 m ahead of it. Inertias: uniform boxes (6 m x 2.5 m; 13.6 m x 2.55 m).

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> v = tractor_semitrailer()
    >>> v.n, v.hitch_offset, round(sum(v.mass))
    (1, (-0.6,), 40000)
    """
    return Vehicle(mass=[7500.0, 32500.0], inertia=[box_inertia(7500.0, 6.0, 2.5), box_inertia(32500.0, 13.6, 2.55)],
                   com=[2.5, 2.5], drawbar=[7.7], hitch_offset=[-0.6], wheelbase=3.7, steer_max=0.7,
                   steer_rate_max=0.4, units="SI")


@_footprinted("truck-dolly-semitrailer")
def truck_dolly_semitrailer() -> Vehicle:
    """A rigid truck towing a dolly and a semitrailer (an EU modular combination of 25.25 m, 60 t):
    truck 5.5 m wheelbase, 24,000 kg laden, tow hitch 1.5 m behind its rear axle; dolly 4.0 m from hitch
    to axle, 2,500 kg, the semitrailer's kingpin on the dolly's axle; semitrailer as in
    :func:`tractor_semitrailer`, 33,500 kg. Typical values; the 25.25 m and 60 t of the European Modular
    System are the limits of Directive 96/53/EC, Art. 4(4).

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> truck_dolly_semitrailer().n
    2
    """
    return Vehicle(mass=[24000.0, 2500.0, 33500.0],
                   inertia=[box_inertia(24000.0, 9.0, 2.55), box_inertia(2500.0, 4.5, 2.4),
                            box_inertia(33500.0, 13.6, 2.55)],
                   com=[2.6, 0.0, 2.5], drawbar=[4.0, 7.7], hitch_offset=[1.5, 0.0], wheelbase=5.5, steer_max=0.65,
                   steer_rate_max=0.4, units="SI")


@_footprinted("car-caravan")
def car_caravan() -> Vehicle:
    """A mid-size car towing a touring caravan: car wheelbase 2.7 m, 1,600 kg with driver, its centre of
    mass 1.2 m ahead of the rear axle, tow ball 1.0 m behind it; caravan 1,300 kg, tow ball 4.5 m ahead of
    its axle, its centre of mass 0.3 m ahead of the axle (a nose load of about 7 % of its weight, the usual
    recommendation). Inertias: uniform boxes (4.8 m x 1.8 m; 6.5 m x 2.3 m). Typical values.

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> car_caravan().hitch_offset
    (1.0,)
    """
    return Vehicle(mass=[1600.0, 1300.0], inertia=[box_inertia(1600.0, 4.8, 1.8), box_inertia(1300.0, 6.5, 2.3)],
                   com=[1.2, 0.3], drawbar=[4.5], hitch_offset=[1.0], wheelbase=2.7, steer_max=0.6,
                   steer_rate_max=1.0, units="SI")


@_footprinted("tugger-train")
def tugger_train() -> Vehicle:
    """An airport baggage (or factory tugger) train: a tow tractor of 1.6 m wheelbase and 2,000 kg pulling
    four loaded carts of 800 kg, each hitched 0.5 m behind the axle of the body in front, 2.0 m from hitch
    to axle, its centre of mass 0.8 m ahead of the axle. Inertias: uniform boxes (2.8 m x 1.3 m; 3.0 m x
    1.5 m). Typical values.

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> tugger_train().n
    4
    """
    cart = 800.0
    return Vehicle(mass=[2000.0] + [cart] * 4, inertia=[box_inertia(2000.0, 2.8, 1.3)] + [box_inertia(cart, 3.0, 1.5)] * 4,
                   com=[0.6] + [0.8] * 4, drawbar=[2.0] * 4, hitch_offset=[0.5] * 4, wheelbase=1.6, steer_max=0.7,
                   steer_rate_max=1.0, units="SI")


@_footprinted("general-2trailer")
def general_2trailer() -> Vehicle:
    """The general 2-trailer with a car-like tractor of Ljungqvist et al., J. Field Robotics 36 (2019), Table 1:
    wheelbase 4.62 m, hitch 1.66 m behind the tractor's rear axle, dolly 3.87 m, semitrailer 8.00 m on the
    dolly's axle, steering lock 0.73 rad and rate 0.8 rad/s. Masses and inertias (that kinematic model has
    none): tractor 9,000 kg, dolly 1,000 kg, semitrailer 20,000 kg, uniform boxes; typical values.

    Returns
    -------
    Vehicle

    Examples
    --------
    >>> general_2trailer().drawbar
    (3.87, 8.0)
    """
    return Vehicle(mass=[9000.0, 1000.0, 20000.0],
                   inertia=[box_inertia(9000.0, 6.5, 2.5), box_inertia(1000.0, 4.0, 2.4), box_inertia(20000.0, 11.0, 2.55)],
                   com=[2.0, 0.0, 3.0], drawbar=[3.87, 8.0], hitch_offset=[1.66, 0.0], wheelbase=4.62, steer_max=0.73,
                   steer_rate_max=0.8, units="SI")


#: The real vehicles by name (``ntrailer simulate --preset NAME``, the explorer, the docs).
PRESETS = registry.own("preset", __name__, globals())

#: Each preset's bodies' footprints (m): what the drawings and the planner's obstacle checks use.
FOOTPRINTS = {
    "tractor-semitrailer": (Footprint(4.9, 1.1, 2.5), Footprint(9.3, 4.3, 2.55)),
    "truck-dolly-semitrailer": (Footprint(7.0, 2.0, 2.55), Footprint(4.0, 0.5, 2.4), Footprint(9.3, 4.3, 2.55)),
    "car-caravan": (Footprint(3.6, 1.2, 1.8), Footprint(5.5, 1.0, 2.3)),
    "tugger-train": ((Footprint(2.2, 0.6, 1.3),) + (Footprint(2.2, 0.8, 1.5),) * 4),
    "general-2trailer": (Footprint(6.0, 1.0, 2.5), Footprint(3.9, 0.5, 2.4), Footprint(9.5, 1.5, 2.55)),
}

#: Where each preset's numbers come from, in one line each (the docs print them).
SOURCES = {
    "tractor-semitrailer": "40 t, 16.5 m, 2.55 m: Directive 96/53/EC Annex I; wheelbase, fifth wheel, load split: "
                           "typical 4x2 tractor and 13.6 m semitrailer; inertias: uniform boxes",
    "truck-dolly-semitrailer": "25.25 m, 60 t: Directive 96/53/EC Art. 4(4) (European Modular System); "
                               "geometry and masses typical; inertias: uniform boxes",
    "car-caravan": "typical mid-size car and touring caravan, nose load about 7 %; inertias: uniform boxes",
    "tugger-train": "typical airport baggage tractor and carts; inertias: uniform boxes",
    "general-2trailer": "geometry and steering limits: Ljungqvist et al., J. Field Robotics 36 (2019), Table 1; "
                        "masses typical; inertias: uniform boxes",
}


def preset(name: str) -> Vehicle:
    """The real vehicle called ``name`` (:data:`PRESETS`), in SI units.

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS`.

    Returns
    -------
    Vehicle

    Raises
    ------
    NTrailerError
        An unknown name, listing the known ones.

    Examples
    --------
    >>> v = preset("car-caravan")
    >>> v.wheelbase, v.units, v.preset
    (2.7, 'SI', 'car-caravan')
    """
    if not isinstance(name, str) or name not in PRESETS:
        raise field_error("preset", name, f"one of {sorted(PRESETS)}")
    return PRESETS[name]().labelled(preset=name)
