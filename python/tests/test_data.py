"""bondcell.Vehicle and bondcell.Cell, run_vehicle and run_cell, against
the command line (to the bit), and the located refusals of data files."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import bondcell
from conftest import assert_same_bits, cli_json, run_cli


def test_run_vehicle_equals_the_cli(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "v.csv"
    summary = cli_json(run_cli(cli, "vehicle", "--vehicle", "vehicles/paper_hev.toml",
                               "--set", "road_load.a=24.153 lbf", "--set", "road_load.b=0.33502 lbf/mph",
                               "--set", "road_load.c=0.014096 lbf/mph^2", "--cycle", "hwfet",
                               "--out", str(out), "--json"))
    car = (bondcell.Vehicle.load("vehicles/paper_hev.toml")
           .set("road_load.a", "24.153 lbf").set("road_load.b", "0.33502 lbf/mph")
           .set("road_load.c", "0.014096 lbf/mph^2"))
    r = bondcell.run_vehicle(car, "hwfet")
    assert_same_bits(r, out)
    assert r.summary == summary
    # The summary's energy balance closes to round-off.
    assert abs(r.summary["energy_balance_relative"]) < 1e-6


def test_run_vehicle_numbers_as_si(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "v.csv"
    summary = cli_json(run_cli(cli, "vehicle", "--set", "vehicle.test_mass=1500",
                               "--cycle", "udds", "--dt-out", "0.5", "--out", str(out), "--json"))
    r = bondcell.run_vehicle(bondcell.Vehicle().set("vehicle.test_mass", 1500), "udds", dt_out=0.5)
    assert_same_bits(r, out)
    assert r.summary == summary


def test_run_cell_equals_the_cli(cli: Path, tmp_path: Path) -> None:
    summary = cli_json(run_cli(cli, "cell", "--cycle", "eudc", "--set", "cell.inertia=0.3 kg m^2",
                               "--out", str(tmp_path), "--json"))
    r = bondcell.run_cell(bondcell.Vehicle(), bondcell.Cell().set("cell.inertia", "0.3 kg m^2"), "eudc")
    assert_same_bits(r, tmp_path / "cell_eudc.csv")
    assert r.summary == summary
    # The cell follows the road within a small fraction of a km/h.
    assert r.summary["max_speed_error_kmh"] < 0.1
    assert np.max(np.abs(r["v_cell_kmh"] - r["v_road_kmh"])) == pytest.approx(
        r.summary["max_speed_error_kmh"], rel=1e-9)


def test_the_default_path_is_the_clis_fast_path(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "v.csv"
    summary = cli_json(run_cli(cli, "vehicle", "--cycle", "udds", "--out", str(out), "--json"))
    r = bondcell.run_vehicle(None, "udds")
    assert_same_bits(r, out)
    assert r.summary == summary
    # RK4 at the control samples, as the library resolves it.
    assert r.summary["path"]["solver"] == "rk4" and "why" in r.summary["path"]


def test_run_vehicle_with_solver_and_backend_equals_the_cli(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "v.csv"
    summary = cli_json(run_cli(cli, "vehicle", "--cycle", "eudc", "--solver", "dopri5",
                               "--backend", "interpreter", "--out", str(out), "--json"))
    r = bondcell.run_vehicle(None, "eudc", solver="dopri5", backend="interpreter")
    assert_same_bits(r, out)
    assert r.summary == summary
    assert r.summary["path"]["solver"] == "dopri5"
    assert r.summary["path"]["backend"] == "interpreter"
    # RK4 with its own step, measured against half the step.
    summary = cli_json(run_cli(cli, "vehicle", "--cycle", "eudc", "--solver", "rk4",
                               "--step", "0.005", "--check-accuracy", "--out", str(out), "--json"))
    r = bondcell.run_vehicle(None, "eudc", solver="rk4", step=0.005, check_accuracy=True)
    assert_same_bits(r, out)
    assert r.summary == summary
    assert r.summary["path"]["step_s"] == 0.005
    assert r.summary["path"]["estimated_error"]["max_speed_kmh"] >= 0.0


def test_run_cell_with_solver_and_backend_equals_the_cli(cli: Path, tmp_path: Path) -> None:
    summary = cli_json(run_cli(cli, "cell", "--cycle", "eudc", "--solver", "dopri5",
                               "--backend", "interpreter", "--out", str(tmp_path), "--json"))
    r = bondcell.run_cell(None, None, "eudc", solver="dopri5", backend="interpreter")
    assert_same_bits(r, tmp_path / "cell_eudc.csv")
    assert r.summary == summary
    assert r.summary["path"]["cell"]["solver"] == "dopri5"
    assert r.summary["path"]["road"]["backend"] == "interpreter"


def test_run_vehicle_on_the_jit_equals_the_cli_and_the_interpreter(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "v.csv"
    summary = cli_json(run_cli(cli, "vehicle", "--cycle", "eudc", "--backend", "jit",
                               "--out", str(out), "--json"))
    r = bondcell.run_vehicle(None, "eudc", backend="jit")
    assert_same_bits(r, out)
    assert r.summary == summary
    assert r.summary["path"]["backend"] == "jit"
    # The JIT's bits are the interpreter's (the backend named apart).
    i = bondcell.run_vehicle(None, "eudc", backend="interpreter")
    for name in r.columns:
        assert np.array_equal(r[name], i[name], equal_nan=True), name
    assert {**r.summary, "path": None} == {**i.summary, "path": None}


def test_bad_path_keywords_name_the_keyword() -> None:
    with pytest.raises(bondcell.UsageError, match="solver"):
        bondcell.run_vehicle(None, "udds", solver="euler")  # type: ignore[arg-type]
    with pytest.raises(bondcell.UsageError, match="backend"):
        bondcell.run_cell(None, None, "udds", backend="gpu")  # type: ignore[arg-type]
    with pytest.raises(bondcell.UsageError, match="step is RK4's"):
        bondcell.run_vehicle(None, "udds", step=0.01)
    with pytest.raises(bondcell.UsageError, match="step"):
        bondcell.run_vehicle(None, "udds", solver="rk4", step=-1.0)
    with pytest.raises(bondcell.UsageError, match="step"):
        bondcell.run_vehicle(None, "udds", solver="rk4", step=math.nan)


def test_wrong_key_path_names_the_key_and_the_override() -> None:
    with pytest.raises(bondcell.SpecError) as e:
        bondcell.Vehicle().set("road_load.q", "24 lbf")
    assert e.value.key == "road_load.q" and e.value.override == "road_load.q=24 lbf"
    assert "unknown key" in e.value.reason
    assert isinstance(e.value, ValueError)


def test_unit_that_does_not_parse_or_fit() -> None:
    with pytest.raises(bondcell.SpecError, match="furlong") as e:
        bondcell.Vehicle().set("vehicle.test_mass", "3 furlong")
    assert e.value.key == "vehicle.test_mass"
    with pytest.raises(bondcell.SpecError) as e:
        bondcell.Cell().set("cell.inertia", "3 kg")
    assert e.value.key == "cell.inertia"


def test_nan_and_impossible_values_are_refused() -> None:
    with pytest.raises(bondcell.SpecError) as e:
        bondcell.Vehicle().set("vehicle.test_mass", math.nan)
    assert e.value.key == "vehicle.test_mass"
    with pytest.raises(bondcell.SpecError, match="greater than zero"):
        bondcell.Vehicle().set("vehicle.test_mass", -3)
    with pytest.raises(TypeError):
        bondcell.Vehicle().set("vehicle.test_mass", [1, 2])  # type: ignore[arg-type]


def test_a_file_error_has_file_line_and_column(tmp_path: Path) -> None:
    f = tmp_path / "car.toml"
    f.write_text('base = "paper_hev"\n\n[vehicle]\ntest_mass = "12 parsecs"\n')
    with pytest.raises(bondcell.SpecError) as e:
        bondcell.Vehicle.load(f)
    assert (e.value.file, e.value.line, e.value.key) == (str(f), 4, "vehicle.test_mass")
    assert e.value.column == 13
    again = pickle.loads(pickle.dumps(e.value))
    assert (again.file, again.line, again.column, again.key) == (str(f), 4, 13, "vehicle.test_mass")


def test_a_refused_set_leaves_the_vehicle_as_it_was() -> None:
    car = bondcell.Vehicle().set("vehicle.test_mass", "1400 kg")
    with pytest.raises(bondcell.SpecError):
        car.set("road_load.q", 1)
    assert car.overrides == ["vehicle.test_mass=1400 kg"]
    other = car.copy().set("vehicle.test_mass", 1500)
    assert car.overrides == ["vehicle.test_mass=1400 kg"] and len(other.overrides) == 2
    mass = [p for p in car.parameters() if p["path"] == "vehicle.test_mass"]
    assert mass and float(mass[0]["value"]) == 1400.0


def test_bad_cycle_and_dt_out() -> None:
    with pytest.raises(bondcell.UsageError, match="neither a standard cycle"):
        bondcell.run_vehicle(None, "nocycle")
    with pytest.raises(bondcell.UsageError, match="positive"):
        bondcell.run_vehicle(None, "udds", dt_out=math.nan)
    with pytest.raises(bondcell.UsageError, match="unit"):
        bondcell.run_vehicle(None, "udds", unit="furlong/h")
    assert "udds" in bondcell.cycles()
