"""Readers of the files the command line writes, into pandas DataFrames (plain ``json``,
``sqlite3`` and pandas; no native code).

- :func:`read_wingbeats`: ``wingbeats.json`` of ``wingfarm fly`` (one row per accepted wingbeat);
- :func:`read_sweep` / :func:`read_sweep_meta`: a sweep's results database (``wingfarm sweep``,
  docs/sweeps.md): the ``points`` table and the ``meta`` table;
- :func:`read_database`: a wingbeat database (``wingfarm db build``, docs/database.md): the
  ``entries`` table and the ``meta`` table;
- :func:`read_store`: every table of any wingfarm SQLite store (sweeps, the wingbeat database).
"""

from __future__ import annotations

import json
import sqlite3
from contextlib import closing
from os import PathLike
from typing import TYPE_CHECKING, Dict, Union

if TYPE_CHECKING:
    import pandas as pd

Path = Union[str, "PathLike[str]"]


def _pandas():
    """pandas, imported on first use: ``import wingfarm`` needs only numpy (pandas is the
    ``wingfarm[pandas]`` extra)."""
    try:
        import pandas
    except ImportError as e:
        raise ImportError("wingfarm.io needs pandas: pip install pandas (or 'wingfarm[pandas]')") from e
    return pandas


def _expand_vectors(df: pd.DataFrame) -> pd.DataFrame:
    """Splits columns of 3-vectors (end positions, velocities) into ``.x``, ``.y``, ``.z``."""
    pd = _pandas()
    for col in list(df.columns):
        values = df[col]
        if len(values) and values.map(lambda v: isinstance(v, list) and len(v) == 3).all():
            parts = pd.DataFrame(values.tolist(), index=df.index, columns=[f"{col}.{a}" for a in "xyz"])
            at = df.columns.get_loc(col)
            df = pd.concat([df.iloc[:, :at], parts, df.iloc[:, at + 1 :]], axis=1)
    return df


def read_wingbeats(path: Path) -> pd.DataFrame:
    """``wingbeats.json`` (``wingfarm fly``) as one row per accepted wingbeat, indexed by
    ``index``: the nested fields flattened with dots (``params.duration``,
    ``verified.terms.p``, ``verified.energy``, ``gap.energy_relative``, ``optimized.end_position.x``,
    …) and the per-wingbeat ``timing`` joined (``wall_s``, ``evaluations_per_s``). The file's
    top-level fields (flight, bird, backend, settings, end, summary) are in ``df.attrs``."""
    pd = _pandas()
    with open(path, encoding="utf-8") as f:
        doc = json.load(f)
    beats = pd.json_normalize(doc.get("wingbeats", []), sep=".")
    if beats.empty:
        beats = pd.DataFrame({"index": pd.Series(dtype="int64")})
    beats = _expand_vectors(beats)
    timing = pd.DataFrame(doc.get("timing", []))
    if not timing.empty:
        beats = beats.merge(timing, on="index", how="left")
    beats = beats.set_index("index")
    beats.attrs = {k: v for k, v in doc.items() if k not in ("wingbeats", "timing")}
    return beats


def read_store(path: Path) -> Dict[str, pd.DataFrame]:
    """Every table of a wingfarm SQLite store, by name (``meta`` included)."""
    pd = _pandas()
    uri = f"file:{path}?mode=ro"
    with closing(sqlite3.connect(uri, uri=True)) as con:
        names = [
            r[0]
            for r in con.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name"
            )
        ]
        return {n: pd.read_sql_query(f'SELECT * FROM "{n}"', con) for n in names}


def read_sweep_meta(path: Path) -> Dict[str, str]:
    """A sweep database's ``meta`` table as a dict (format, spec, backend, adapter, points, …)."""
    uri = f"file:{path}?mode=ro"
    with closing(sqlite3.connect(uri, uri=True)) as con:
        return dict(con.execute("SELECT key, value FROM meta"))


def _read_table(path: Path, table: str) -> pd.DataFrame:
    """``table`` of a store indexed by ``idx``, rows in index order, its ``meta`` in ``df.attrs``."""
    pd = _pandas()
    uri = f"file:{path}?mode=ro"
    with closing(sqlite3.connect(uri, uri=True)) as con:
        df = pd.read_sql_query(f'SELECT * FROM "{table}" ORDER BY idx', con, index_col="idx")
        df.attrs = dict(con.execute("SELECT key, value FROM meta"))
    return df


def read_sweep(path: Path) -> pd.DataFrame:
    """A sweep database's ``points`` table (docs/sweeps.md), indexed by ``idx``: one column per
    axis (named by its key, e.g. ``params.duration``), ``status``, ``energy``, ``e_p`` … ``e_b``
    (NaN unless ok), ``end_speed``, ``end_altitude``, ``steps``. The ``meta`` table is in
    ``df.attrs``."""
    return _read_table(path, "points")


def read_database(path: Path) -> pd.DataFrame:
    """A wingbeat database's ``entries`` table (``wingfarm db build``, docs/database.md), indexed
    by ``idx``: ``feature.<name>`` (the ten features), ``status``, ``param.<name>`` (the 27
    wingbeat parameters), ``energy`` and ``e_p`` … ``e_b`` (verified on the f64 reference),
    ``energy_optimized`` and ``e_*_optimized`` (as the backend scored them), ``gap``,
    ``start_energy``, ``evaluations``, ``generations``, ``seed``, ``warm_start``, ``wall_s``. The
    ``meta`` table (``format``, ``spec``, ``spec_sha256``, ``bird_sha256``, ``features``, …) is in
    ``df.attrs``."""
    return _read_table(path, "entries")
