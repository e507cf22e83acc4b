"""Parameter sweeps above :mod:`impctl.experiment`: variants, engines (local pool, Dask), the table.

    from impctl.sweep import make_spec, run_sweep, LocalEngine
    spec = make_spec(grid=["environment.stiffness_npm=1000,5000"], seeds=2)
    result = run_sweep("quickstart", spec, "results/sweep_quickstart", LocalEngine())
"""

from .engines import DaskEngine, LocalEngine, SerialEngine, default_workers
from .runner import SweepProgress, SweepResult, run_sweep, run_variant, summary_row
from .spec import SweepSpec, Variant, make_spec, variants
from .table import read_table, rows_to_table, write_table

__all__ = [
    "DaskEngine",
    "LocalEngine",
    "SerialEngine",
    "SweepProgress",
    "SweepResult",
    "SweepSpec",
    "Variant",
    "default_workers",
    "make_spec",
    "read_table",
    "rows_to_table",
    "run_sweep",
    "run_variant",
    "summary_row",
    "variants",
    "write_table",
]
