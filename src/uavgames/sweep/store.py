"""A sweep's output folder: ``sweep.json`` (the spec), the Parquet dataset ``table/``, figures.

``table/`` holds one part file ``part-<hash>.parquet`` per finished task, each written to a hidden
temporary name (``.part-<hash>.parquet.tmp``) and renamed, so a killed sweep leaves only complete parts
(readers of the folder, ``pyarrow.dataset`` or ``pandas.read_parquet``, skip hidden files).  A rerun reads
the ``row_key`` column of the parts and runs only the rows that are missing.  The folder is locked like a
``uavgames run`` folder (``.uavgames.lock``) while a sweep uses it.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from uavgames.core.jsonio import dumps, loads_strict, write_json
from uavgames.core.outputs import output_errors
from uavgames.core.runner import _lock, _make_folder, _probe
from uavgames.errors import OutputError, SweepMismatchError
from uavgames.sweep.spec import Point, SweepSpec

__all__ = ["SweepStore", "TABLE_DIR", "SPEC_NAME", "BASE_COLUMNS", "rows_to_table", "METRIC_PREFIX"]

TABLE_DIR = "table"
SPEC_NAME = "sweep.json"
#: metric columns are named ``metrics.<metric name>``
METRIC_PREFIX = "metrics."
#: the columns every row has, before the grid keys (then ``exit_reason`` ... and the metrics)
BASE_COLUMNS = ("row_key", "point", "sample", "seed")
_RUN_COLUMNS = (("exit_reason", pa.string()), ("message", pa.string()), ("error", pa.string()),
                ("elapsed_s", pa.float64()), ("batched", pa.bool_()), ("worker_pid", pa.int64()))
_TYPES = {"bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64(), "string": pa.string(),
          "json": pa.string()}


def _param_value(value: Any, column_type: str) -> Any:
    if column_type == "json":
        return dumps(value)
    if column_type == "float64":
        return float(value)
    return value


def _metric_type(values: list) -> pa.DataType:
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, str) for v in present):
        return pa.string()
    if all(isinstance(v, float) for v in present):
        return pa.float64()
    return pa.string()


def rows_to_table(spec: SweepSpec, points: list[Point], records: list[dict]) -> pa.Table:
    """One Arrow table of finished points: parameters, run outcome and flattened metrics per row."""
    types = {a.key: a.column_type for a in spec.axes}
    cols: dict[str, tuple[pa.DataType, list]] = {
        "row_key": (pa.string(), [p.key for p in points]),
        "point": (pa.int64(), [p.index for p in points]),
        "sample": (pa.int64(), [p.sample for p in points]),
        "seed": (pa.int64(), [p.seed for p in points]),
    }
    for a in spec.axes:
        cols[a.key] = (_TYPES[types[a.key]], [_param_value(dict(p.params)[a.key], types[a.key]) for p in points])
    src = {"worker_pid": "pid"}
    for name, typ in _RUN_COLUMNS:
        cols[name] = (typ, [r.get(src.get(name, name)) for r in records])
    names: list[str] = []
    for r in records:
        names.extend(m for m in r["metrics"] if m not in names)
    for m in names:
        vals = [r["metrics"].get(m) for r in records]
        typ = _metric_type(vals)
        if typ == pa.string():
            vals = [None if v is None else (v if isinstance(v, str) else dumps(v)) for v in vals]
        cols[METRIC_PREFIX + m] = (typ, vals)
    return pa.table({k: pa.array(v, type=t) for k, (t, v) in cols.items()})


class SweepStore:
    """The output folder of one sweep (created, proven writable and locked on construction)."""

    def __init__(self, out_dir: str | os.PathLike) -> None:
        self.folder = Path(out_dir)
        _make_folder(self.folder)
        _probe(self.folder)
        self._fd: int | None = _lock(self.folder)
        self.table_dir = self.folder / TABLE_DIR

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> "SweepStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the spec -----------------------------------------------------------------------------------
    def check(self, spec: SweepSpec) -> bool:
        """True when the folder already holds this sweep (its rows will be skipped), False when it holds none;
        another sweep's folder is a :class:`SweepMismatchError`.  Writes nothing but the tidy-up of
        temporary part files a killed sweep left."""
        path = self.folder / SPEC_NAME
        if not path.exists():
            if self.table_dir.exists() and any(self.table_dir.iterdir()):
                raise SweepMismatchError(f"{self.table_dir} has files but {path} is missing: it was not made by "
                                         "uavgames sweep; choose a new --out")
            return False
        try:
            old = loads_strict(path.read_text(encoding="utf-8"))
            old_hash = old["spec_hash"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise SweepMismatchError(f"{path} is not a readable sweep spec ({exc}); choose a new --out") from None
        if old_hash != spec.spec_hash:
            raise SweepMismatchError(
                f"output folder {self.folder} holds the table of another sweep (spec {old_hash}, scenario "
                f"{old.get('scenario_name')!r}, grid {[g[0] for g in old.get('grid', [])]}); this one is "
                f"{spec.spec_hash} (scenario {spec.name!r}, grid {[a.key for a in spec.axes]}). Rows of two "
                "sweeps are never mixed: choose a new --out, or delete the folder to start over")
        self._tidy()
        return True

    def record(self, spec: SweepSpec) -> None:
        """Write ``sweep.json`` (when missing) and create ``table/``."""
        with output_errors(self.table_dir):
            self.table_dir.mkdir(exist_ok=True)
        path = self.folder / SPEC_NAME
        if not path.exists():
            write_json(path, spec.to_doc())

    def _tidy(self) -> None:
        """Remove temporary part files a killed sweep left behind (the folder is locked: none is in flight)."""
        with output_errors(self.table_dir):
            self.table_dir.mkdir(exist_ok=True)
            for p in self.table_dir.glob(".part-*.tmp"):
                p.unlink(missing_ok=True)

    # -- the table ----------------------------------------------------------------------------------
    def parts(self) -> list[Path]:
        return sorted(self.table_dir.glob("part-*.parquet")) if self.table_dir.exists() else []

    def done_keys(self) -> set[str]:
        """Row keys of every finished row."""
        keys: set[str] = set()
        for p in self.parts():
            keys.update(self._read(p, columns=["row_key"]).column("row_key").to_pylist())
        return keys

    @staticmethod
    def _read(path: Path, columns: list[str] | None = None) -> pa.Table:
        try:
            return pq.read_table(path, columns=columns)
        except (OSError, pa.ArrowException) as exc:
            raise OutputError(f"part file {path} cannot be read ({exc}); delete it to run its rows again") from None

    def write_part(self, spec: SweepSpec, points: list[Point], records: list[dict]) -> Path:
        """Write one finished task's rows as a part file (temporary name + rename)."""
        table = rows_to_table(spec, points, records)
        digest = hashlib.sha256("".join(p.key for p in points).encode()).hexdigest()[:16]
        path = self.table_dir / f"part-{digest}.parquet"
        tmp = self.table_dir / f".{path.name}.tmp"
        try:
            with output_errors(path):
                pq.write_table(table, tmp)
                os.replace(tmp, path)
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return path

    def read_table(self) -> pa.Table:
        """Every finished row (one row per key; columns unified over the parts, missing values null)."""
        tables = [self._read(p) for p in self.parts()]
        if not tables:
            return pa.table({c: pa.array([], type=pa.string() if c == "row_key" else pa.int64())
                             for c in BASE_COLUMNS})
        table = pa.concat_tables(tables, promote_options="permissive")
        keys = table.column("row_key").to_pylist()
        seen: set[str] = set()
        keep = [i for i, k in enumerate(keys) if not (k in seen or seen.add(k))]
        table = table.take(pa.array(keep, type=pa.int64())) if len(keep) != len(keys) else table
        return table.sort_by([("point", "ascending"), ("sample", "ascending")])
