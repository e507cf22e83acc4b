"""impctl sweep: variants, the table, resume, Ctrl-C, and the Dask engine against the local one."""

from __future__ import annotations

import json

import pytest

from impctl.cli import main
from impctl.exceptions import ImpctlError
from impctl.sweep import DaskEngine, LocalEngine, make_spec, read_table, run_sweep, run_variant, variants
from impctl.sweep.spec import split_values

TINY = ["outputs.plots=false", "outputs.viewer=false", "outputs.trajectory=false", "simulation.duration_s=0.3"]


def test_values_split_on_top_level_commas_only():
    assert split_values("1, [2, 3], 'a,b', {x: 1, y: 2}") == ["1", "[2, 3]", "'a,b'", "{x: 1, y: 2}"]


def test_variants_cross_grid_random_samples_and_seeds_in_a_fixed_order():
    spec = make_spec(["a.b=1,2", "c=x,y,z"], ["d=uniform(0, 1)", "e=choice(3, 4)"], samples=2, seeds=2,
                     base_seed=7)
    vs = variants(spec, "scenario")
    assert len(vs) == 2 * 3 * 2 * 2
    assert [v.index for v in vs] == list(range(24))
    assert [v.seed for v in vs[:4]] == [7, 8, 7, 8]
    assert vs[0].values["a.b"] == 1 and vs[0].values["c"] == "x" and vs[-1].values["c"] == "z"
    # the random draws are shared by every grid point, and the same on every call
    draws = {(v.values["d"], v.values["e"]) for v in vs}
    assert len(draws) == 2
    assert [v.variant_id for v in variants(spec, "scenario")] == [v.variant_id for v in vs]
    assert len({v.variant_id for v in vs}) == 24
    # a changed scenario changes every id (resume re-runs it)
    assert variants(spec, "other")[0].variant_id != vs[0].variant_id
    assert vs[0].overrides == ['a.b=1', 'c="x"', f"d={json.dumps(vs[0].values['d'])}", f"e={vs[0].values['e']}"]


@pytest.mark.parametrize("args, message", [
    (dict(grid=["novalue"]), "--grid expects KEY=..., got 'novalue'"),
    (dict(random=["k=gauss(1, 2)"]), "--random k: expected DIST(params) with DIST one of uniform, loguniform, "
                                     "normal, randint, choice, e.g. uniform(1000, 20000); got 'gauss(1, 2)'"),
    (dict(random=["k=uniform(2, 1)"]), "--random k: uniform(lo, hi) needs lo <= hi, got 2, 1"),
    (dict(random=["k=loguniform(0, 1)"]), "--random k: loguniform needs lo > 0, got 0"),
    (dict(grid=["k=1,2"], samples=3), "--samples needs at least one --random KEY=DIST"),
    (dict(grid=["k=1"], random=["k=uniform(0, 1)"]), "key 'k' is given both in --grid and --random"),
])
def test_bad_sweep_arguments_are_clear_errors(args, message):
    with pytest.raises(ImpctlError) as exc:
        make_spec(**args)
    assert str(exc.value) == message


def test_cli_sweep_bad_key_exits_2_before_running(tmp_path, capsys):
    code = main(["sweep", "quickstart", "--grid", "environment.stifness_npm=1,2", "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert code == 2 and "environment.stifness_npm: unknown key" in err
    assert not (tmp_path / "s" / "results.parquet").exists()


def test_an_invalid_drawn_value_is_a_row_not_a_crash(tmp_path):
    row = run_variant("quickstart", [*TINY, "environment.stiffness_npm=-5"], 0, str(tmp_path))
    assert row["status"] == "invalid" and "environment.stiffness_npm: must be > 0, got -5" in row["status_reason"]


class _InterruptingEngine:
    """Runs tasks in this process and raises KeyboardInterrupt after ``n`` of them (a Ctrl-C)."""

    name, workers = "fake", 1

    def __init__(self, n):
        self.n, self.cancelled = n, False

    def run(self, fn, tasks):
        for i, args in enumerate(tasks):
            if i == self.n:
                raise KeyboardInterrupt
            yield i, fn(*args)

    def cancel(self):
        self.cancelled = True


def test_ctrl_c_keeps_finished_variants_and_a_rerun_resumes(tmp_path):
    spec = make_spec(["environment.stiffness_npm=2000,4000,8000"], fixed=TINY)
    out = tmp_path / "sw"
    first = run_sweep("quickstart", spec, out, _InterruptingEngine(2))
    assert first.interrupted and first.n_run == 2
    assert read_table(out / "results.parquet").num_rows == 2
    second = run_sweep("quickstart", spec, out, _InterruptingEngine(99))
    assert not second.interrupted and (second.n_skipped, second.n_run) == (2, 1)
    table = read_table(out / "results.parquet").to_pydict()
    assert table["variant"] == [0, 1, 2]
    assert table["environment.stiffness_npm"] == [2000.0, 4000.0, 8000.0]
    assert set(table["status"]) == {"ok"}
    for key in ("metrics.position_error_rms_m", "controller.params.damping_ratio", "seed", "status_reason"):
        assert key in table
    assert all((out / "variants" / vid / "summary.json").is_file() for vid in table["variant_id"])


def test_dask_local_cluster_gives_the_same_table_as_the_local_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = make_spec(["environment.stiffness_npm=2000,8000"], ["controller.params.damping_ratio=uniform(0.6, 1.4)"],
                     samples=1, seeds=2, fixed=TINY)
    local = run_sweep("quickstart", spec, tmp_path / "local", LocalEngine(2))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  scheduler_port=0) as cluster, distributed.Client(cluster) as client:
        dask = run_sweep("quickstart", spec, tmp_path / "dask", DaskEngine(client=client))
    assert local.n_run == dask.n_run == 4
    a, b = read_table(tmp_path / "local" / "results.parquet"), read_table(tmp_path / "dask" / "results.parquet")
    assert a.column_names == b.column_names
    assert a.equals(b)
    assert a.num_rows == 4 and set(a.column("status").to_pylist()) == {"ok"}
