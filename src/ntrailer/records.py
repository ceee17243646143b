"""Typed results: frozen dataclasses that also read as mappings (python-control's response objects).

A result type subclasses :class:`Record` and is declared ``@dataclass(frozen=True, eq=False)``: its
fields are attributes (``info.steps``), keys (``info["steps"]``, ``{**info}``) and a JSON-ready dict
(:meth:`Record.to_dict`); it equals any mapping with the same items (a plain dict included).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields

__all__ = ["Record"]


class Record(Mapping):
    """Mixin for frozen dataclasses: read-only mapping access to the fields, and ``to_dict()``.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True, eq=False)
    ... class Point(Record):
    ...     x: float
    ...     y: float
    >>> p = Point(1.0, 2.0)
    >>> p["y"], dict(p), p.to_dict() == {"x": 1.0, "y": 2.0}
    (2.0, {'x': 1.0, 'y': 2.0}, True)
    """

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self._keys()}

    def __eq__(self, other) -> bool:
        return isinstance(other, Mapping) and dict(self.items()) == dict(other.items())

    def __getitem__(self, key: str):
        if key not in self._keys():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self._keys())

    def __len__(self) -> int:
        return len(self._keys())

    @classmethod
    def _keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))
