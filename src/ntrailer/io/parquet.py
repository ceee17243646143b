"""A Trajectory's table as Parquet (the ``parquet`` extra: ``pip install "ntrailer[parquet]"``, pyarrow)."""

from __future__ import annotations

import os

from ..errors import NTrailerError

__all__ = ["write_parquet"]


def write_parquet(tmp: str | os.PathLike[str], named: list[str], units: list[str], rows, unit_system: str) -> None:
    """Write the table ``rows`` (samples x columns) to the (temporary) path ``tmp``: columns named ``named``, each
    field's unit in its metadata (``unit``), the unit system in the schema's (``unit_system``).

    Parameters
    ----------
    tmp : str or os.PathLike
    named : list of str
        The columns' names (``column [unit]``).
    units : list of str
        Each column's unit.
    rows : numpy.ndarray
    unit_system : str

    Raises
    ------
    NTrailerError
        Without pyarrow: the extra to install.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> import pyarrow.parquet as pq
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "t.parquet"
    >>> write_parquet(out, ["time [s]"], ["s"], np.array([[0.0], [1.0]]), "SI")
    >>> pq.read_table(out).schema.field("time [s]").metadata
    {b'unit': b's'}
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise NTrailerError("`to` = 'parquet' needs pyarrow: pip install \"ntrailer[parquet]\" (or write csv or json)",
                            field="to", value="parquet", allowed="csv, json") from None
    fields = [pa.field(name, pa.float64(), metadata={"unit": unit}) for name, unit in zip(named, units)]
    schema = pa.schema(fields, metadata={"unit_system": unit_system})
    pq.write_table(pa.Table.from_arrays([pa.array(rows[:, j]) for j in range(len(named))], schema=schema), tmp)
