"""The sweep's results table: rows (dicts) → one Parquet file, written atomically (pyarrow).

Each column gets one type: bool, int64, float64 (ints and floats mixed), or string (anything
else as JSON text); None is null. pyarrow comes with the ``sweep`` extra.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Sequence
from pathlib import Path

from ..exceptions import ImpctlError
from ..trajectory import _json_default, atomic_write_bytes


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ImpctlError("the sweep table needs pyarrow: pip install 'impctl[sweep]'") from None
    return pa, pq


def _column(pa, values: list):
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.int64())
    if present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return pa.array([None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)
                         for v in values], type=pa.float64())
    text = [None if v is None else (v if isinstance(v, str) else json.dumps(v, default=_json_default))
            for v in values]
    return pa.array(text, type=pa.string())


def rows_to_table(rows: list[dict], lead: Sequence[str] = ()):
    pa, _ = _pyarrow()
    keys: list[str] = []
    seen = set()
    for k in lead:
        if k not in seen and any(k in r for r in rows):
            keys.append(k)
            seen.add(k)
    rest = sorted({k for r in rows for k in r} - seen)
    keys += rest
    return pa.table({k: _column(pa, [r.get(k) for r in rows]) for k in keys})


def write_table(path: Path, rows: list[dict], lead: Sequence[str] = ()) -> Path:
    _, pq = _pyarrow()
    table = rows_to_table(rows, lead)
    buf = io.BytesIO()
    pq.write_table(table, buf)
    atomic_write_bytes(Path(path), buf.getvalue())
    return Path(path)


def read_table(path: Path):
    _, pq = _pyarrow()
    return pq.read_table(path)
