"""bondcell.Model against the command line (to the bit), closed forms and
the located errors of a model text."""

from __future__ import annotations

import math
import pickle
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import bondcell
from conftest import assert_same_bits, cli_json, run_cli

DC = "models/reference/dc_motor.bg"


def test_simulate_equals_the_cli_to_the_bit(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "dc.csv"
    # dc_motor has no inputs; its supply is the parameter V0.
    summary = cli_json(run_cli(cli, "simulate", DC, "--t-end", "10", "--set", "k=0.15",
                               "--set", "V0=2", "--out", str(out), "--json"))
    r = bondcell.Model.load(DC).simulate(10.0, params={"k": 0.15, "V0": 2})
    assert_same_bits(r, out)
    summary["out"] = None
    assert r.summary == summary


def test_simulate_rk4_outputs_and_dt_out_equal_the_cli(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "rk4.csv"
    summary = cli_json(run_cli(cli, "simulate", DC, "--t-end", "2", "--solver", "rk4",
                               "--step", "0.001", "--dt-out", "0.05", "--outputs", "J.f,La.f",
                               "--out", str(out), "--json"))
    r = bondcell.Model.load(DC).simulate(2.0, solver="rk4", step=0.001, dt_out=0.05,
                                         outputs=["J.f", "La.f"])
    assert_same_bits(r, out)
    assert r.names == ["t", "La.p", "J.p", "J.f", "La.f"]
    assert r.summary["solver"] == summary["solver"] == "rk4"


def test_inputs_over_time_equal_the_cli_input_file(cli: Path, tmp_path: Path) -> None:
    model = "models/reference/pi_cruise.bg"
    t = np.arange(0, 30.5, 0.5)
    r_ref = np.where(t < 10, 1.0, 2.0)
    table = tmp_path / "r.csv"
    table.write_text("t,r\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, r_ref)))
    out = tmp_path / "pi.csv"
    cli_json(run_cli(cli, "simulate", model, "--t-end", "30", "--inputs", str(table),
                     "--out", str(out), "--json"))
    r = bondcell.Model.load(model).simulate(30.0, inputs={"t": t, "r": r_ref})
    assert_same_bits(r, out)


def test_dc_motor_eigenvalues_are_the_closed_form() -> None:
    m = bondcell.Model.load(DC)
    p = m.parameters
    lin = m.linearize()
    # L di/dt = V - R i - k w, J dw/dt = k i - b w: the characteristic
    # polynomial s^2 + (R/L + b/J) s + (R b + k^2)/(L J).
    R, L, k, J, b = p["Ra_val"], p["La_val"], p["k"], p["J_val"], p["b_val"]
    tr, det = R / L + b / J, (R * b + k * k) / (L * J)
    closed = np.roots([1.0, tr, det])
    assert np.allclose(np.sort_complex(lin.eigenvalues), np.sort_complex(closed), rtol=1e-12)
    assert lin.a.shape == (2, 2) and lin.states == m.states
    assert np.isclose(np.trace(lin.a), -tr) and np.isclose(np.linalg.det(lin.a), det)


def test_linearize_with_params_moves_the_modes() -> None:
    lin = bondcell.Model.load(DC).linearize(params={"b_val": 0.01})
    R, L, k, J, b = 1.0, 0.5, 0.1, 0.01, 0.01
    assert np.isclose(np.trace(lin.a), -(R / L + b / J))


def test_equations_and_check_equal_the_cli(cli: Path) -> None:
    m = bondcell.Model.load("models/fig3_road.bg")
    for flags, latex in (([], False), (["--latex"], True)):
        proc = run_cli(cli, "equations", "models/fig3_road.bg", *flags)
        assert proc.returncode == 0
        assert m.equations(latex=latex) == proc.stdout
    assert "\\frac" in m.equations(latex=True) or "\\dot" in m.equations(latex=True)
    assert m.check() == cli_json(run_cli(cli, "check", "models/fig3_road.bg", "--json"))


def test_syntax_error_raises_model_error_with_its_place() -> None:
    text = "param m = 2\nSe F = 1\nI mass = m *\n"
    with pytest.raises(bondcell.ModelError) as e:
        bondcell.Model.from_text(text, "bad.bg")
    err = e.value
    assert (err.file, err.line) == ("bad.bg", 3)
    assert err.column is not None and err.column >= 10
    assert "bad.bg:3:" in str(err)
    assert err.diagnostics[0]["line"] == 3
    again = pickle.loads(pickle.dumps(err))
    assert (again.file, again.line, again.column, str(again)) == (err.file, err.line, err.column, str(err))


def test_a_model_without_equations_names_its_element() -> None:
    m = bondcell.Model.load("models/fig9_extended_cell.bg")
    assert not m.sound
    with pytest.raises(bondcell.ModelError) as e:
        m.simulate(1.0)
    assert e.value.file == "models/fig9_extended_cell.bg" and e.value.line is not None
    assert "C_cell" in str(e.value)
    with pytest.raises(bondcell.ModelError):
        m.equations()


@pytest.mark.parametrize("bad, kind, words", [
    ({"params": {"k": math.nan}}, bondcell.UsageError, "finite"),
    ({"params": {"kk": 1.0}}, bondcell.UsageError, "kk"),
    ({"inputs": {"nope": 1.0}}, bondcell.UsageError, "nope"),
    ({"init": {"J.p": math.inf}}, bondcell.UsageError, "finite"),
    ({"solver": "euler"}, bondcell.UsageError, "euler"),
    ({"solver": "rk4", "rtol": 1e-3}, bondcell.UsageError, "rtol"),
    ({"params": {"J_val": -1.0}}, bondcell.UsageError, "J_val"),
])
def test_bad_settings_raise_usage_errors(bad: dict, kind: type, words: str) -> None:
    with pytest.raises(kind, match=words):
        bondcell.Model.load(DC).simulate(1.0, **bad)


def test_bad_t_end_and_missing_file() -> None:
    with pytest.raises(bondcell.UsageError, match="t-end"):
        bondcell.Model.load(DC).simulate(-1.0)
    with pytest.raises(bondcell.UsageError, match="nope.bg"):
        bondcell.Model.load("nope.bg")
    assert issubclass(bondcell.UsageError, ValueError)


def test_result_frames() -> None:
    r = bondcell.Model.load(DC).simulate(1.0)
    df = r.to_pandas()
    assert list(df.columns) == r.names and len(df) == len(r) == 501
    assert np.array_equal(df["J.p"].to_numpy(), r["J.p"])
    pl = pytest.importorskip("polars")
    frame = r.to_polars()
    assert isinstance(frame, pl.DataFrame) and frame.columns == r.names
    assert np.array_equal(frame["J.p"].to_numpy(), r["J.p"])
    assert pickle.loads(pickle.dumps(r)).columns.keys() == r.columns.keys()
    with pytest.raises(KeyError, match="J.p"):
        r["nope"]


def test_simulate_releases_the_gil() -> None:
    # A thread counting in Python while the main thread is inside a run:
    # with the GIL held it could not count at all until the run ends.
    m = bondcell.Model.load(DC)
    counter = [0]
    done = threading.Event()

    def count() -> None:
        while not done.is_set():
            counter[0] += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        before = counter[0]
        start = time.perf_counter()
        m.simulate(1.0, solver="rk4", step=2e-6, dt_out=0.01)
        took = time.perf_counter() - start
        during = counter[0] - before
    finally:
        done.set()
        t.join()
    assert took > 0.05, "the run is too short to tell"
    assert during > 10_000 * took, (during, took)
