"""run_many and sweep: results in order and bit for bit those of the runs
alone; a sweep's table the same on threads, processes and Dask."""

from __future__ import annotations

from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path
from typing import Any, Callable

import pytest

import bondcell
from conftest import cli_json, run_cli

DC = "models/reference/dc_motor.bg"

MOTOR = {
    "model": DC,
    "t_end": 1.0,
    "keep": ["final.J.p", "final.La.p", "steps"],
    "grid": {"V0": [1.0, 2.0, 3.0], "k": [0.1, 0.2]},
    "lhs": {"samples": 4, "seed": 1, "ranges": {"Ra_val": [0.5, 2.0]}},
}


def test_run_many_equals_the_runs_alone_in_order(cli: Path) -> None:
    jobs: list[dict[str, Any]] = [
        {"model": DC, "t_end": 2.0, "params": {"k": 0.05 + 0.01 * i}} for i in range(12)
    ]
    jobs.append({"vehicle": bondcell.Vehicle().set("vehicle.test_mass", "1400 kg"), "cycle": "eudc"})
    jobs.append({"model": bondcell.Model.from_text(Path(DC).read_text(), "dc.bg"), "t_end": 1.0})
    many = bondcell.run_many(jobs, threads=2)
    alone = [bondcell.run_many([j], threads=1)[0] for j in jobs]
    assert many == alone
    # Each job's own result: they all differ, so a result out of its
    # place would not equal the run alone.
    finals = [m["final"]["J.p"] for m in many[:12]]
    assert len(set(finals)) == 12
    # The same as the command line's --json and as Model.simulate.
    cli_summary = cli_json(run_cli(cli, "simulate", DC, "--t-end", "2", "--set", "k=0.05", "--json"))
    cli_summary.pop("out")
    many[0].pop("out", None)
    assert many[0] == cli_summary
    r = bondcell.Model.load(DC).simulate(2.0, params={"k": 0.05})
    assert r.summary["final"] == many[0]["final"]
    assert many[12] == bondcell.run_vehicle(jobs[12]["vehicle"], "eudc").summary


def test_a_failed_job_is_its_error_in_its_place() -> None:
    jobs = [
        {"model": DC, "t_end": 1.0},
        {"model": "nope.bg", "t_end": 1.0},
        {"vehicle": None, "set": {"road_load.q": 1}},
        {"model": DC, "t_end": 1.0, "params": {"k": float("nan")}},
        {"model": DC, "t_end": 1.0},
    ]
    out = bondcell.run_many(jobs, return_exceptions=True)
    assert out[0] == out[4] and isinstance(out[0], dict)
    assert isinstance(out[1], bondcell.UsageError) and "nope.bg" in str(out[1])
    assert isinstance(out[2], bondcell.SpecError) and out[2].key == "road_load.q"
    assert isinstance(out[3], bondcell.UsageError) and "finite" in str(out[3])
    with pytest.raises(bondcell.UsageError, match="nope.bg"):
        bondcell.run_many(jobs)
    with pytest.raises(bondcell.UsageError, match="threads"):
        bondcell.run_many(jobs, threads=0)
    with pytest.raises(bondcell.UsageError, match="no key"):
        bondcell.run_many([{"model": DC, "t_end": 1.0, "tend": 2}])


def test_vehicle_and_cell_jobs_take_the_path_keywords() -> None:
    path = {"solver": "dopri5", "backend": "interpreter"}
    jobs: list[dict[str, Any]] = [
        {"vehicle": None, "cycle": "eudc", **path},
        {"vehicle": None, "cell": None, "cycle": "eudc", **path},
        {"vehicle": None, "cycle": "eudc", "solver": "rk4", "step": 0.005, "check_accuracy": True},
        {"vehicle": None, "cycle": "eudc", "solver": "euler"},
        {"vehicle": None, "cell": None, "cycle": "eudc", "backend": "gpu"},
        {"vehicle": None, "cycle": "eudc", "step": 0.01},
    ]
    out = bondcell.run_many(jobs, threads=2, return_exceptions=True)
    assert out[0] == bondcell.run_vehicle(None, "eudc", **path).summary
    assert out[1] == bondcell.run_cell(None, None, "eudc", **path).summary
    assert out[2] == bondcell.run_vehicle(None, "eudc", solver="rk4", step=0.005,
                                          check_accuracy=True).summary
    assert out[0]["path"]["solver"] == "dopri5"
    for i, word in ((3, "solver"), (4, "backend"), (5, "step")):
        assert isinstance(out[i], bondcell.UsageError) and word in str(out[i]), out[i]


def test_a_model_job_with_a_syntax_error_has_its_place(tmp_path: Path) -> None:
    bad = tmp_path / "bad.bg"
    bad.write_text("Se F = 1\nI m = 2 *\n")
    [err] = bondcell.run_many([{"model": bad, "t_end": 1.0}], return_exceptions=True)
    assert isinstance(err, bondcell.ModelError)
    assert (err.file, err.line) == (str(bad), 2)


def test_sweep_equals_the_cli_table(cli: Path, tmp_path: Path) -> None:
    spec = tmp_path / "motor.toml"
    spec.write_text(Path("examples/sweeps/motor.toml").read_text())
    proc = run_cli(cli, "sweep", str(spec), "--csv", str(tmp_path / "cli.csv"),
                   "--parquet", str(tmp_path / "cli.parquet"))
    assert proc.returncode == 0, proc.stderr
    import pandas

    ours = bondcell.sweep(spec, csv=tmp_path / "py.csv", parquet=tmp_path / "py.parquet")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert (tmp_path / "py.parquet").read_bytes() == (tmp_path / "cli.parquet").read_bytes()
    theirs = pandas.read_csv(tmp_path / "cli.csv")
    assert list(ours.columns) == list(theirs.columns) and len(ours) == 24
    assert ours["final.J.p"].tolist() == theirs["final.J.p"].tolist()


def test_a_vehicle_sweep_takes_the_path_keys() -> None:
    spec = {"vehicle": "vehicles/paper_hev.toml", "cycle": "eudc", "solver": "dopri5",
            "backend": "interpreter", "keep": ["fuel.l_per_100km", "path.solver", "path.backend"],
            "grid": {"vehicle.test_mass": ["1300 kg", "1400 kg"]}}
    table = bondcell.sweep(spec)
    assert table["error"].isna().all() and len(table) == 2
    assert set(table["path.solver"]) == {"dopri5"} and set(table["path.backend"]) == {"interpreter"}
    for mass, fuel in zip(["1300 kg", "1400 kg"], table["fuel.l_per_100km"]):
        car = bondcell.Vehicle.load("vehicles/paper_hev.toml").set("vehicle.test_mass", mass)
        alone = bondcell.run_vehicle(car, "eudc", solver="dopri5", backend="interpreter")
        assert fuel == alone.summary["fuel"]["l_per_100km"]
    with pytest.raises(bondcell.SpecError, match="step"):
        bondcell.sweep({"vehicle": "vehicles/paper_hev.toml", "step": 0.01})


class Recording(Executor):
    """A thread pool that records how many runs each task holds."""

    def __init__(self) -> None:
        self.pool = ThreadPoolExecutor(2)
        self.sizes: list[int] = []

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        self.sizes.append(len(args[1]))
        return self.pool.submit(fn, *args, **kwargs)


def test_sweep_on_executors_gives_the_serial_table() -> None:
    serial = bondcell.sweep(MOTOR)
    assert len(serial) == 24 and serial["error"].isna().all()
    with ThreadPoolExecutor(2) as ex:
        assert bondcell.sweep(MOTOR, ex).equals(serial)
    with ProcessPoolExecutor(2) as ex:
        assert bondcell.sweep(MOTOR, ex).equals(serial)


def test_sweep_tasks_are_sized_by_the_asked_work() -> None:
    spec = dict(MOTOR, grid={"V0": [1.0 + 0.01 * i for i in range(40)], "k": [0.1, 0.2]})
    serial = bondcell.sweep(spec)
    small, large = Recording(), Recording()
    assert bondcell.sweep(spec, small, task_seconds=1e-4).equals(serial)
    assert bondcell.sweep(spec, large, task_seconds=10.0).equals(serial)
    # Every run once: the pilot's here, the rest in the tasks.
    assert sum(small.sizes) < len(serial) and sum(large.sizes) <= len(serial)
    # Ten seconds of work is more than the whole sweep: one task; a tenth
    # of a millisecond is less than a run: tasks of a run or a few.
    assert len(large.sizes) == 1
    assert len(small.sizes) > 20 and max(small.sizes) < 20, small.sizes
    # Equal tasks but the last, which holds the rest.
    assert len(set(small.sizes[:-1])) == 1


def test_sweep_errors_are_rows_and_bad_specs_are_refused() -> None:
    spec = dict(MOTOR, grid={"V0": [1.0, 2.0], "J_val": [0.01, -1.0]})
    table = bondcell.sweep(spec)
    assert table["error"].notna().sum() == 8 and table["error"].isna().sum() == 8
    assert all("J_val" in e for e in table["error"].dropna())
    with pytest.raises(bondcell.SpecError):
        bondcell.sweep({"model": DC, "t_end": 1.0, "grid": {"V0": "one"}})
    with pytest.raises(bondcell.SpecError):
        bondcell.sweep({"t_end": 1.0})


def test_sweep_on_a_dask_cluster_gives_the_serial_table() -> None:
    distributed = pytest.importorskip("distributed")
    serial = bondcell.sweep(MOTOR)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as cluster:
        with distributed.Client(cluster) as client:
            assert bondcell.sweep(MOTOR, client, task_seconds=0.05).equals(serial)
