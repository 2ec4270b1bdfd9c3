"""bondcell: bond graph models of HEV powertrains and their dynamometer
test cells, from Python.

The runs are the command line's (``bondcell simulate``, ``vehicle``,
``cell``), to the bit: the same library, compiled into this package.

>>> import bondcell
>>> m = bondcell.Model.load("models/reference/dc_motor.bg")
>>> r = m.simulate(10.0)
>>> df = r.to_pandas()
>>> car = bondcell.Vehicle().set("road_load.a", "24.153 lbf")
"""

from __future__ import annotations

from ._bondcell import __version__
from ._data import Cell, Vehicle, cycles, run_cell, run_vehicle
from ._jobs import run_many, sweep
from ._errors import Error, ModelError, RunError, SpecError, UsageError
from ._model import Linearization, Model
from ._result import Result

__all__ = [
    "Cell",
    "Error",
    "Linearization",
    "Model",
    "ModelError",
    "Result",
    "RunError",
    "SpecError",
    "UsageError",
    "Vehicle",
    "__version__",
    "cycles",
    "run_cell",
    "run_many",
    "run_vehicle",
    "sweep",
]
