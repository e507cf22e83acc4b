"""Run a sweep: every variant is a normal ``run_scenario`` in its own results folder.

Sweep directory (``--out``, default ``results/sweep_<scenario>``)::

    sweep.json                  the spec, the scenario, the variants (index, id, values, seed)
    variants/<id>/              each variant's results (summary.json, trajectory.npz, ...)
    variants/<id>/row.json      written by the client when the variant finished: its table row
    results.parquet             the table: one row per finished variant (pyarrow)

Resumable: a variant whose ``row.json`` exists is not run again (ids hash the scenario file, the
overrides and the seed, so a changed scenario re-runs). Ctrl-C cancels what has not finished
and writes the table of the finished variants.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..exceptions import ImpctlError
from ..trajectory import _json_default, atomic_write_text
from .spec import SweepSpec, Variant, variants
from .table import write_table

ROW_FILE = "row.json"
# columns first in the table (then the swept keys, then everything else sorted)
LEAD_COLUMNS = ("variant", "variant_id", "seed", "status", "status_reason")


def _flatten(obj, prefix: str, out: dict) -> None:
    """Nested mappings → dotted keys; lists → JSON text (one scalar type per column)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(obj, (list, tuple)):
        out[prefix] = json.dumps(obj, default=_json_default, allow_nan=True)
    elif isinstance(obj, float) and not math.isfinite(obj):
        out[prefix] = None
    else:
        out[prefix] = obj


def summary_row(summary: dict) -> dict:
    """A table row from a summary.json: every resolved scenario key (dotted, as ``--set`` names
    them), every metric (``metrics.…``), status and status_reason."""
    row: dict = {}
    _flatten(summary.get("scenario", {}), "", row)
    metrics = {k: v for k, v in summary.get("metrics", {}).items()}
    _flatten(metrics, "metrics", row)
    row["status"] = summary.get("status")
    row["status_reason"] = summary.get("status_reason", summary.get("message", "")) or ""
    return row


def run_variant(scenario: str, overrides: list[str], seed: int, out_dir: str) -> dict:
    """Worker: load the scenario with ``overrides`` and ``seed``, run it into ``out_dir``, return
    its table row. A variant that cannot run (an invalid drawn value, say) is a row with status
    ``invalid`` and the message."""
    from ..experiment import run_scenario
    from ..scenario import load_scenario

    try:
        s = load_scenario(scenario, overrides, seed=seed)
        result = run_scenario(s, Path(out_dir))
    except ImpctlError as exc:
        return {"status": "invalid", "status_reason": str(exc)}
    return summary_row(result.summary)


def scenario_digest(path: Path) -> str:
    return f"{path.resolve()}:{hashlib.sha1(path.read_bytes()).hexdigest()}"


@dataclass
class SweepResult:
    out_dir: Path
    rows: list[dict] = field(default_factory=list)
    table_path: Path | None = None
    n_total: int = 0
    n_run: int = 0
    n_skipped: int = 0
    interrupted: bool = False
    elapsed_s: float = 0.0

    @property
    def statuses(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.rows:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out


class SweepProgress:
    """``[####....] 12/50 variants  (2 not ok)  10.3 s  ETA 31 s`` on one line (a terminal) or one
    line per finished variant (a log)."""

    def __init__(self, total: int, already: int, stream=sys.stderr):
        self.total, self.done, self.stream = total, already, stream
        self.start_done = already
        self.t0 = time.perf_counter()
        self.bad = 0
        self.tty = getattr(stream, "isatty", lambda: False)()

    def __call__(self, row: dict) -> None:
        self.done += 1
        self.bad += row.get("status") != "ok"
        elapsed = time.perf_counter() - self.t0
        ran = self.done - self.start_done
        eta = elapsed / ran * (self.total - self.done) if ran else math.nan
        width = 24
        filled = int(width * self.done / max(self.total, 1))
        text = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} variants"
                f"  ({self.bad} not ok)  {elapsed:.1f} s  ETA {eta:.0f} s")
        if self.tty:
            self.stream.write("\r" + text + ("\n" if self.done >= self.total else ""))
        else:
            self.stream.write(f"variant {row.get('variant')} {row.get('status')}: " + text + "\n")
        self.stream.flush()

    def finish(self) -> None:
        if self.tty and self.done < self.total:
            self.stream.write("\n")
            self.stream.flush()


def run_sweep(scenario_path: str, spec: SweepSpec, out_dir: Path, engine, *,
              progress: Callable[[dict], None] | None = None, make_progress=None) -> SweepResult:
    """Run every unfinished variant of ``spec`` on ``engine``; write the table. Returns the result
    (``interrupted`` after Ctrl-C: finished variants and the table are kept)."""
    from ..scenario import load_scenario, resolve_scenario_path

    path = resolve_scenario_path(scenario_path)
    vs = variants(spec, scenario_digest(path))
    if not vs:
        raise ImpctlError("the sweep has no variants")
    # the first variant is validated here, so that a misspelt key fails before anything runs
    load_scenario(str(path), [*spec.fixed, *vs[0].overrides], seed=vs[0].seed)
    out_dir = Path(out_dir)
    vdir = out_dir / "variants"
    vdir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "sweep.json", json.dumps({
        "scenario": str(path), "spec": spec.to_json(),
        "variants": [{"variant": v.index, "variant_id": v.variant_id, "seed": v.seed, "values": v.values}
                     for v in vs]}, indent=2, default=_json_default) + "\n")

    result = SweepResult(out_dir=out_dir, n_total=len(vs))
    rows: dict[int, dict] = {}
    todo: list[Variant] = []
    for v in vs:
        marker = vdir / v.variant_id / ROW_FILE
        if marker.is_file():
            try:
                rows[v.index] = json.loads(marker.read_text())
                continue
            except (OSError, json.JSONDecodeError):
                pass  # a damaged marker: run the variant again
        todo.append(v)
    result.n_skipped = len(rows)
    if make_progress is not None:
        progress = make_progress(len(vs), len(rows))
    t0 = time.perf_counter()
    tasks = [(str(path), [*spec.fixed, *v.overrides], v.seed, str(vdir / v.variant_id)) for v in todo]
    try:
        for i, row in engine.run(run_variant, tasks):
            v = todo[i]
            full = {"variant": v.index, "variant_id": v.variant_id, "seed": v.seed, **row}
            for k, val in v.values.items():
                full.setdefault(k, val)
            atomic_write_text(vdir / v.variant_id / ROW_FILE,
                              json.dumps(full, default=_json_default, allow_nan=True) + "\n")
            rows[v.index] = full
            result.n_run += 1
            if progress is not None:
                progress(full)
    except KeyboardInterrupt:
        engine.cancel()
        result.interrupted = True
    finally:
        if progress is not None and hasattr(progress, "finish"):
            progress.finish()
        result.elapsed_s = time.perf_counter() - t0
        result.rows = [rows[i] for i in sorted(rows)]
        if result.rows:
            result.table_path = write_table(out_dir / "results.parquet", result.rows,
                                            lead=[*LEAD_COLUMNS, *spec.grid, *spec.random])
    return result
