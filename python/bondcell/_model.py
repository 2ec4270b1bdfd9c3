"""bondcell.Model: a bond graph model file, checked, printed, linearised
and simulated as the command line does it."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from . import _bondcell
from ._errors import UsageError
from ._result import Result

#: An input's value: a constant, or values over time (with a ``t`` key).
InputValue = Union[float, Sequence[float], npt.NDArray[np.float64]]

SOLVERS = ("auto", "rk4", "dopri5", "stiff")


def _settings(what: str, values: Mapping[str, float] | None) -> list[tuple[str, float]]:
    """``{name: value}`` as (name, float) pairs, every value finite."""
    if values is None:
        return []
    if not isinstance(values, Mapping):
        raise TypeError(f"{what} is a mapping of names to numbers, not {type(values).__name__}")
    out = []
    for name, value in values.items():
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise UsageError(f"bondcell: {what} `{name}` = {value!r}: not a number") from None
        if not math.isfinite(x):
            raise UsageError(f"bondcell: {what} `{name}` = {x}: the value must be finite")
        out.append((str(name), x))
    return out


def _inputs(
    inputs: Mapping[str, InputValue] | None,
) -> tuple[list[tuple[str, float]], list[float] | None, list[tuple[str, list[float]]]]:
    """Constant inputs, and inputs over time (with their ``t``)."""
    if inputs is None:
        return [], None, []
    if not isinstance(inputs, Mapping):
        raise TypeError(f"inputs is a mapping of names to values, not {type(inputs).__name__}")
    constant: dict[str, float] = {}
    over_time: list[tuple[str, list[float]]] = []
    t: list[float] | None = None
    for name, value in inputs.items():
        if np.ndim(value) == 0:
            if name == "t":
                raise UsageError("bondcell: inputs `t` is the time column of inputs over time: give it as an array")
            constant[name] = value  # type: ignore[assignment]
        else:
            column = [float(v) for v in np.asarray(value, dtype=np.float64).ravel()]
            if name == "t":
                t = column
            else:
                over_time.append((str(name), column))
    if over_time and t is None:
        raise UsageError("bondcell: inputs over time need a `t` array (s, from 0, evenly spaced)")
    if t is not None and not over_time:
        raise UsageError("bondcell: inputs `t` without any input over time")
    return _settings("input", constant), t, over_time


@dataclass(frozen=True)
class Linearization:
    """``dx = A·x + B·u``, ``y = C·x + D·u`` around an operating point, and
    the eigenvalues of A (as ``bondcell linearize`` prints them)."""

    states: list[str]
    inputs: list[str]
    outputs: list[str]
    a: npt.NDArray[np.float64]
    b: npt.NDArray[np.float64]
    c: npt.NDArray[np.float64]
    d: npt.NDArray[np.float64]
    eigenvalues: npt.NDArray[np.complex128]


class Model:
    """A bond graph model (``.bg``) loaded once: its graph, causality and
    state equations. Load one with :meth:`load` or :meth:`from_text`; a
    text with errors raises :class:`bondcell.ModelError` with the file, line
    and column.
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: _bondcell.Model) -> None:
        if not isinstance(inner, _bondcell.Model):
            raise TypeError("use Model.load(path) or Model.from_text(text)")
        self._inner = inner

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Model:
        """Read and load the model file ``path``."""
        return cls(_bondcell.Model.load(os.fspath(path)))

    @classmethod
    def from_text(cls, text: str, name: str = "<text>") -> Model:
        """Load model text; ``name`` stands for it in messages."""
        return cls(_bondcell.Model.from_text(text, name))

    @property
    def name(self) -> str:
        """The name in messages: the path as given, or ``from_text``'s name."""
        return self._inner.name

    @property
    def text(self) -> str:
        """The model's text."""
        return self._inner.text

    @property
    def parameters(self) -> dict[str, float]:
        """Every parameter's value in SI, in declaration order."""
        return {n: v for n, v, _ in self._inner.parameters}

    @property
    def units(self) -> dict[str, str | None]:
        """The unit written for each parameter (or None)."""
        return {n: u for n, _, u in self._inner.parameters}

    @property
    def inputs(self) -> list[str]:
        """The inputs, in order."""
        return self._inner.inputs

    @property
    def states(self) -> list[str]:
        """The state variables (empty when the model has no equations)."""
        return self._inner.states

    @property
    def warnings(self) -> list[str]:
        """Warnings of the model text, each with its place."""
        return self._inner.warnings

    @property
    def sound(self) -> bool:
        """Whether the model has state equations (``check`` passes)."""
        return self._inner.sound

    def __repr__(self) -> str:
        return f"<bondcell.Model {self.name!r}: {len(self.states)} states, inputs {self.inputs}>"

    def check(self) -> dict[str, Any]:
        """The causality report of ``bondcell check --json``: strokes per
        bond, states, derivative causality, loops, conflicts."""
        report: dict[str, Any] = json.loads(self._inner._check())
        return report

    def equations(self, latex: bool = False, bonds: bool = False) -> str:
        """The state equations as ``bondcell equations`` prints them (LaTeX
        with ``latex``; every bond's effort and flow with ``bonds``). A
        model without equations raises :class:`bondcell.ModelError`."""
        return self._inner.equations(latex, bonds)

    def linearize(
        self,
        at: float = 0.0,
        states: Mapping[str, float] | None = None,
        inputs: Mapping[str, float] | None = None,
        params: Mapping[str, float] | None = None,
    ) -> Linearization:
        """A, B, C, D and the eigenvalues at time ``at``, states ``states``
        (the initial state otherwise) and inputs ``inputs`` (0 otherwise),
        with parameter values ``params``."""
        names, (a, b, c, d), ev = self._inner._linearize(
            float(at),
            _settings("state", states),
            _settings("input", inputs),
            _settings("parameter", params),
        )
        n, m, p = (len(x) for x in names)

        def matrix(buf: bytes, rows: int, cols: int) -> npt.NDArray[np.float64]:
            return np.frombuffer(buf, dtype=np.float64).reshape(rows, cols).copy()

        return Linearization(
            states=names[0],
            inputs=names[1],
            outputs=names[2],
            a=matrix(a, n, n),
            b=matrix(b, n, m),
            c=matrix(c, p, n),
            d=matrix(d, p, m),
            eigenvalues=np.array([complex(re, im) for re, im in ev], dtype=np.complex128),
        )

    def simulate(
        self,
        t_end: float,
        params: Mapping[str, float] | None = None,
        inputs: Mapping[str, InputValue] | None = None,
        outputs: Iterable[str] | None = None,
        solver: str = "auto",
        dt_out: float | None = None,
        init: Mapping[str, float] | None = None,
        rtol: float | None = None,
        atol: float | None = None,
        step: float | None = None,
    ) -> Result:
        """Integrate from 0 to ``t_end`` seconds, as ``bondcell simulate``
        does (the same columns, to the bit).

        ``params`` sets parameter values; ``inputs`` gives each input a
        constant value, or values over time held from sample to sample
        (arrays, with a ``t`` array from 0, evenly spaced); ``outputs``
        names the variables to record (every bond and signal by default;
        the states always); ``solver`` is ``auto``, ``rk4``, ``dopri5`` or
        ``stiff``; ``dt_out`` the output interval (``t_end/500``);
        ``init`` initial states; ``rtol``/``atol`` the adaptive solvers'
        tolerances, ``step`` RK4's step. The GIL is released while it runs.
        """
        return Result(*self._inner._simulate(Model._simulate_args(
            t_end, params, inputs, outputs, solver, dt_out, init, rtol, atol, step
        )))

    @staticmethod
    def _simulate_args(
        t_end: float,
        params: Mapping[str, float] | None = None,
        inputs: Mapping[str, InputValue] | None = None,
        outputs: Iterable[str] | None = None,
        solver: str = "auto",
        dt_out: float | None = None,
        init: Mapping[str, float] | None = None,
        rtol: float | None = None,
        atol: float | None = None,
        step: float | None = None,
    ) -> dict[str, Any]:
        constant, t, over_time = _inputs(inputs)
        if isinstance(outputs, str):
            outputs = [outputs]
        listed = None
        if outputs is not None:
            listed = []
            for name in outputs:
                if name not in listed:
                    listed.append(str(name))
        return {
            "t_end": float(t_end),
            "params": _settings("parameter", params),
            "inputs": constant,
            "inputs_t": t,
            "inputs_columns": over_time,
            "init": _settings("initial state", init),
            "outputs": listed,
            "solver": str(solver),
            "dt_out": None if dt_out is None else float(dt_out),
            "rtol": None if rtol is None else float(rtol),
            "atol": None if atol is None else float(atol),
            "step": None if step is None else float(step),
        }
