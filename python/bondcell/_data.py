"""bondcell.Vehicle and bondcell.Cell: the data files of the command line,
with overrides; run_vehicle and run_cell."""

from __future__ import annotations

import os
from typing import Any, Literal, Union

from . import _bondcell
from ._result import Result


def _parameters(rows: list[tuple[str, str, str, str]]) -> list[dict[str, str]]:
    return [{"path": p, "value": v, "unit": u, "from": f} for p, v, u, f in rows]


class Vehicle:
    """A vehicle data file (TOML, ``vehicles/``) with overrides, as
    ``bondcell vehicle --vehicle FILE --set PATH=VALUE`` reads it; the
    paper's HEV of Table I when no path is given. Every override is checked
    when set: a wrong key path, a unit that does not parse or fit, or a
    value the physics refuses raises :class:`bondcell.SpecError` with the
    place (file, line, column or the override) and the key path.
    """

    __slots__ = ("_inner",)

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self._inner = _bondcell.Vehicle(None if path is None else os.fspath(path), [])

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Vehicle:
        """The vehicle file ``path``."""
        return cls(path)

    def set(self, path: str, value: float | int | str) -> Vehicle:
        """Set the parameter at key path ``path`` (``"road_load.a"``) to
        ``value``, a number in SI or a string with its unit
        (``"24.153 lbf"``); returns the vehicle, so that calls chain. A
        wrong key, unit or value raises :class:`bondcell.SpecError` now and
        leaves the vehicle as it was; a group switched to another form
        (``road_load.a``) waits for its other keys (``.b``, ``.c``)."""
        self._inner = self._inner.with_value(path, value)
        return self

    def copy(self) -> Vehicle:
        """An independent copy (its own overrides from now on)."""
        other = Vehicle.__new__(Vehicle)
        other._inner = self._inner
        return other

    @property
    def path(self) -> str | None:
        """The file, or None for the paper's HEV."""
        return self._inner.path

    @property
    def overrides(self) -> list[str]:
        """The overrides, ``PATH=VALUE``, in the order set."""
        return self._inner.overrides

    @property
    def name(self) -> str:
        """The vehicle's name."""
        return self._inner.name

    def parameters(self) -> list[dict[str, str]]:
        """Every parameter as resolved (``bondcell vehicle show --json``):
        path, value in SI, unit, where it came from."""
        return _parameters(self._inner.parameters())

    @property
    def complete(self) -> bool:
        """False while an override has switched a group to another form
        whose other keys are not set yet (``road_load.a`` before ``.b``
        and ``.c``); a run then raises :class:`bondcell.SpecError`."""
        return self._inner.complete

    def __repr__(self) -> str:
        name = self.name if self.complete else "(incomplete)"
        return f"<bondcell.Vehicle {name!r} from {self.path or 'vehicles/paper_hev.toml'}, {len(self.overrides)} overrides>"

    def __reduce__(self) -> tuple[Any, ...]:
        return (_vehicle, (self.path, self.overrides))


class Cell:
    """A test cell data file (TOML, ``cells/``) with overrides, as
    ``bondcell cell --cell FILE --set cell.PATH=VALUE`` reads it; the
    paper's cell of Table II when no path is given. Key paths start with
    ``cell.`` as on the command line (``"cell.inertia"``)."""

    __slots__ = ("_inner",)

    def __init__(self, path: str | os.PathLike[str] | None = None) -> None:
        self._inner = _bondcell.Cell(None if path is None else os.fspath(path), [])

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Cell:
        """The cell file ``path``."""
        return cls(path)

    def set(self, path: str, value: float | int | str) -> Cell:
        """Set ``path`` (``"cell.inertia"``) to ``value`` (a number in SI or
        a string with its unit, ``"0.3 kg m^2"``); returns the cell."""
        self._inner = self._inner.with_value(path, value)
        return self

    def copy(self) -> Cell:
        """An independent copy."""
        other = Cell.__new__(Cell)
        other._inner = self._inner
        return other

    @property
    def path(self) -> str | None:
        """The file, or None for the paper's cell."""
        return self._inner.path

    @property
    def overrides(self) -> list[str]:
        """The overrides, ``cell.PATH=VALUE``, in the order set."""
        return self._inner.overrides

    @property
    def name(self) -> str:
        """The cell's name."""
        return self._inner.name

    def parameters(self) -> list[dict[str, str]]:
        """Every parameter as resolved: path, value in SI, unit, origin."""
        return _parameters(self._inner.parameters())

    @property
    def complete(self) -> bool:
        """False while an override has switched a group to another form
        whose other keys are not set yet; a run then raises
        :class:`bondcell.SpecError`."""
        return self._inner.complete

    def __repr__(self) -> str:
        name = self.name if self.complete else "(incomplete)"
        return f"<bondcell.Cell {name!r} from {self.path or 'cells/paper_cell.toml'}, {len(self.overrides)} overrides>"

    def __reduce__(self) -> tuple[Any, ...]:
        return (_cell, (self.path, self.overrides))


def _vehicle(path: str | None, overrides: list[str]) -> Vehicle:
    v = Vehicle.__new__(Vehicle)
    v._inner = _bondcell.Vehicle(path, overrides)
    return v


def _cell(path: str | None, overrides: list[str]) -> Cell:
    c = Cell.__new__(Cell)
    c._inner = _bondcell.Cell(path, overrides)
    return c


#: The integrators of ``solver=``: RK4 at the control samples (or the
#: period divided while the model's fastest mode needs it) unless the
#: model is stiff (then Dormand-Prince at 1e-9) for ``"auto"``.
_Solver = Union[Literal["auto"], Literal["rk4"], Literal["dopri5"], Literal["stiff"]]

#: How the equations are evaluated: native C when the C compiler runs, else
#: the JIT (``"auto"``, ``"native"``), the Cranelift JIT alone (``"jit"``),
#: or the tape interpreter; all give the same bits.
_Backend = Union[Literal["auto"], Literal["native"], Literal["jit"], Literal["interpreter"]]


def run_vehicle(
    vehicle: Vehicle | None = None,
    cycle: str | os.PathLike[str] = "udds",
    *,
    dt_out: float = 0.1,
    unit: str | None = None,
    balance_soc: bool = False,
    solver: _Solver = "auto",
    step: float | None = None,
    backend: _Backend = "auto",
    check_accuracy: bool = False,
) -> Result:
    """Drive ``vehicle`` (the paper's HEV by default) on the road over
    ``cycle`` (a standard cycle, see :func:`cycles`, or a CSV file whose
    speed is in ``unit``: ``km/h``, ``mph`` or ``m/s``), as ``bondcell
    vehicle`` does: the CSV's columns every ``dt_out`` seconds and the JSON
    summary (fuel, SAE J2951 drive quality, EPA trace tolerance, energy
    balance, and ``path``: how it was integrated and why) as
    ``result.summary``. The GIL is released while it runs.

    The path is the command line's: ``solver`` (``--solver``: ``"auto"``,
    RK4 at the control samples unless the model is stiff; ``"rk4"``,
    ``"dopri5"``, ``"stiff"``), ``step`` (``--step``, RK4's step in
    seconds, with ``solver="rk4"`` only), ``backend`` (``--backend``:
    ``"auto"``, ``"native"``, ``"jit"``, ``"interpreter"``) and ``check_accuracy``
    (``--check-accuracy``: a second, refined run and the estimated error
    in ``summary["path"]["estimated_error"]``). The same keywords give the
    same bits as the same flags. A bad value raises
    :class:`bondcell.UsageError` naming the keyword."""
    v = vehicle if vehicle is not None else Vehicle()
    return Result(
        *_bondcell.run_vehicle(
            v._inner, os.fspath(cycle), float(dt_out), unit, bool(balance_soc),
            solver, None if step is None else float(step), backend, bool(check_accuracy),
        )
    )


def run_cell(
    vehicle: Vehicle | None = None,
    cell: Cell | None = None,
    cycle: str | os.PathLike[str] = "udds",
    *,
    dt_out: float = 0.1,
    unit: str | None = None,
    solver: _Solver = "auto",
    step: float | None = None,
    backend: _Backend = "auto",
    check_accuracy: bool = False,
) -> Result:
    """Drive ``vehicle``'s powertrain on the test cell ``cell`` (the paper's
    car and cell by default) over ``cycle``, and on the road to compare, as
    ``bondcell cell`` does: the columns of ``cell_CYCLE.csv`` and the JSON
    summary (speed and torque errors, energy through the cell, limits, and
    ``path``: how the road and the cell run were integrated).

    ``solver``, ``step``, ``backend`` and ``check_accuracy`` are the
    command line's ``--solver``, ``--step``, ``--backend`` and
    ``--check-accuracy`` (see :func:`run_vehicle`), for both runs."""
    v = vehicle if vehicle is not None else Vehicle()
    c = cell if cell is not None else Cell()
    return Result(
        *_bondcell.run_cell(
            v._inner, c._inner, os.fspath(cycle), float(dt_out), unit,
            solver, None if step is None else float(step), backend, bool(check_accuracy),
        )
    )


def cycles() -> dict[str, str]:
    """The standard drive cycles: id (as ``cycle`` takes it) to name."""
    return dict(_bondcell.cycles())
