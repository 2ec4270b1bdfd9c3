"""bondcell.run_many and bondcell.sweep: many runs on threads (rayon, the
GIL released), and parameter sweeps on this machine or on any
concurrent.futures.Executor, a dask.distributed Client among them."""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, Union

from . import _bondcell
from ._data import Cell, Vehicle
from ._errors import Error, UsageError
from ._model import Model

if TYPE_CHECKING:
    import pandas

#: A job: ``{"model": PATH or Model, "t_end": T, "params": {...}, ...}``
#: (the keywords of :meth:`Model.simulate`), ``{"vehicle": PATH or
#: Vehicle or None, "cycle": "udds", "set": {...}}`` or the same with a
#: ``"cell"`` (PATH or Cell or None); a vehicle or cell job takes the
#: keywords of :func:`run_vehicle` / :func:`run_cell` as keys (``dt_out``,
#: ``unit``, ``balance_soc``, ``solver``, ``step``, ``backend``,
#: ``check_accuracy``).
Job = Mapping[str, Any]

#: A sweep spec: the keys of ``bondcell sweep SPEC.toml`` as a dict, or
#: the path of a TOML or JSON spec file.
Spec = Union[Mapping[str, Any], str, "os.PathLike[str]"]

_MODEL_KEYS = {
    "model", "t_end", "params", "inputs", "init", "outputs", "solver", "dt_out",
    "rtol", "atol", "step",
}
_PATH_KEYS = {"solver", "step", "backend", "check_accuracy"}
_DATA_KEYS = {"vehicle", "cell", "cycle", "set", "dt_out", "unit", "balance_soc"} | _PATH_KEYS


def _overrides(set_: Mapping[str, Any] | Iterable[str] | None) -> list[str]:
    if set_ is None:
        return []
    if isinstance(set_, Mapping):
        return [_bondcell._override(str(k), v) for k, v in set_.items()]
    if isinstance(set_, str):
        return [set_]
    return [str(s) for s in set_]


def _file(x: Any, cls: type) -> tuple[str | None, list[str]]:
    """A data file's path and overrides, from a path, an object or None."""
    if x is None:
        return None, []
    if isinstance(x, cls):
        return x.path, x.overrides  # type: ignore[attr-defined]
    return os.fspath(x), []


def _normalise(i: int, job: Job) -> dict[str, Any]:
    """A job as the compiled half takes it: every key present."""
    if not isinstance(job, Mapping):
        raise TypeError(f"job {i} is a dict, not {type(job).__name__}")
    out: dict[str, Any] = {
        "kind": "vehicle", "model": None, "text": None, "sim": None, "vehicle": None,
        "cell": None, "set": [], "cycle": "udds", "unit": None, "dt_out": 0.1,
        "balance_soc": False, "solver": "auto", "step": None, "backend": "auto",
        "check_accuracy": False,
    }
    if "model" in job:
        unknown = set(job) - _MODEL_KEYS
        if unknown:
            raise UsageError(f"bondcell: job {i}: a model job has no key {sorted(unknown)} (keys: {sorted(_MODEL_KEYS)})")
        if "t_end" not in job:
            raise UsageError(f"bondcell: job {i}: a model job needs its `t_end`")
        model = job["model"]
        out["kind"] = "model"
        if isinstance(model, Model):
            file, name, text = model._inner._source
            if file is None:
                out["text"] = (name, text)
            else:
                out["model"] = file
        else:
            out["model"] = os.fspath(model)
        settings = {k: v for k, v in job.items() if k != "model"}
        out["sim"] = Model._simulate_args(**settings)
        return out
    unknown = set(job) - _DATA_KEYS
    if unknown:
        raise UsageError(f"bondcell: job {i}: a vehicle or cell job has no key {sorted(unknown)} (keys: {sorted(_DATA_KEYS)}; a model job names its `model`)")
    vfile, vset = _file(job.get("vehicle"), Vehicle)
    out["vehicle"] = vfile
    if "cell" in job:
        out["kind"] = "cell"
        cfile, cset = _file(job["cell"], Cell)
        out["cell"] = cfile
        out["set"] = vset + cset + _overrides(job.get("set"))
        if job.get("balance_soc"):
            raise UsageError(f"bondcell: job {i}: balance_soc is for a vehicle on the road, not on the cell")
    else:
        out["set"] = vset + _overrides(job.get("set"))
        out["balance_soc"] = bool(job.get("balance_soc", False))
    out["cycle"] = os.fspath(job.get("cycle", "udds"))
    out["unit"] = job.get("unit")
    out["dt_out"] = float(job.get("dt_out", 0.1))
    # The path, as run_vehicle's keywords (checked by the compiled half).
    for k in ("solver", "backend"):
        if k in job:
            if not isinstance(job[k], str):
                raise UsageError(f"bondcell: job {i}: {k} = {job[k]!r}: a string")
            out[k] = job[k]
    if job.get("step") is not None:
        out["step"] = float(job["step"])
    out["check_accuracy"] = bool(job.get("check_accuracy", False))
    return out


def run_many(
    jobs: Iterable[Job],
    threads: int | None = None,
    *,
    return_exceptions: bool = False,
) -> list[Any]:
    """Run ``jobs`` on ``threads`` threads (one per core by default) with
    the GIL released: their JSON summaries, in the order of the jobs, each
    bit for bit what the same run gives alone (and what the command line's
    ``--json`` prints). A model is read once for all its jobs and compiled
    once per parameter set.

    A job that fails raises its exception (:class:`bondcell.ModelError`,
    :class:`bondcell.SpecError`, ...) after all have run, or, with
    ``return_exceptions``, stands in its place in the list.
    """
    if threads is not None and (not isinstance(threads, int) or threads < 1):
        raise UsageError(f"bondcell: threads = {threads!r}: a number of threads, at least 1")
    normal: list[Any] = []
    for i, j in enumerate(jobs):
        try:
            normal.append(_normalise(i, j))
        except Error as e:
            # Refused before it runs, but still in its place.
            normal.append(e)
    ran = iter(_bondcell.run_many([n for n in normal if isinstance(n, dict)], threads))
    out: list[Any] = []
    for i, r in enumerate(n if isinstance(n, Error) else next(ran) for n in normal):
        if isinstance(r, str):
            out.append(json.loads(r))
        elif return_exceptions:
            out.append(r)
        else:
            if isinstance(r, BaseException) and hasattr(r, "add_note"):
                r.add_note(f"(job {i})")
            raise r
    return out


def _spec_arg(spec: Spec) -> tuple[str, str, bool]:
    """(name, text, is JSON) of a spec dict or file."""
    if isinstance(spec, Mapping):
        return ("<sweep spec>", json.dumps(dict(spec)), True)
    path = os.fspath(spec)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise UsageError(f"bondcell sweep: cannot read `{path}`: {e}") from None
    return (path, text, path.endswith(".json"))


def _frame(columns: list[str], cells: list[list[Any]]) -> pandas.DataFrame:
    """The table as a DataFrame: floats as float64 (NaN where empty),
    whole numbers and booleans nullable where a cell is empty, texts as
    objects."""
    import numpy as np
    import pandas

    # The cells are Python values of the column's kind; pandas-stubs'
    # overloads do not follow that, hence Any.
    pd: Any = pandas
    data: dict[str, Any] = {}
    for name, values in zip(columns, cells):
        present = [v for v in values if v is not None]
        if present and all(isinstance(v, bool) for v in present):
            dtype = "bool" if len(present) == len(values) else "boolean"
            data[name] = pd.array(values, dtype=dtype)
        elif present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
            dtype = "int64" if len(present) == len(values) else "Int64"
            data[name] = pd.array(values, dtype=dtype)
        elif present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
            data[name] = np.array([np.nan if v is None else float(v) for v in values])
        else:
            data[name] = pd.array(values, dtype=object)
    frame: pandas.DataFrame = pd.DataFrame(data, columns=columns)
    return frame


def _run_batch(spec: tuple[str, str, bool], indices: list[int], threads: int | None = 1) -> list[Any]:
    """One task of a sweep on an executor: the rows of the runs at
    ``indices``. Module-level, so that worker processes import it."""
    return _bondcell.sweep_batch(spec, list(indices), threads)


class _Submitter(Protocol):
    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Any: ...


def _pilot(arg: tuple[str, str, bool], n: int, task_seconds: float, rows: list[Any]) -> tuple[int, int]:
    """Time the first runs here, in batches doubling until one takes a
    quarter of ``task_seconds`` (or 5 % of the runs are done), to size the
    tasks: runs per task for ``task_seconds`` of work each (Dask costs
    about a millisecond a task; a task of a second keeps that near 0.1 %).
    A batch costs a fixed time (reading and compiling the model) plus a
    time per run; two batches tell them apart. Their rows go to ``rows``;
    returns (runs done, runs per task)."""
    done, size = 0, 1
    timed: list[tuple[int, float]] = []
    while done < n:
        batch = list(range(done, min(done + size, n)))
        start = time.perf_counter()
        rows.extend(_run_batch(arg, batch, 1))
        took = time.perf_counter() - start
        done += len(batch)
        timed.append((len(batch), took))
        if took >= task_seconds / 4 or done >= max(1, n // 20):
            break
        size *= 2
    (s2, t2) = timed[-1]
    per_run = t2 / s2
    if len(timed) >= 2:
        (s1, t1) = timed[-2]
        if s2 > s1 and t2 > t1:
            per_run = (t2 - t1) / (s2 - s1)
    return done, max(1, math.ceil(task_seconds / max(per_run, 1e-7)))


def _batches(indices: Sequence[int], size: int) -> list[list[int]]:
    return [list(indices[k:k + size]) for k in range(0, len(indices), size)]


def sweep(
    spec: Spec,
    executor: _Submitter | None = None,
    *,
    threads: int | None = None,
    csv: str | os.PathLike[str] | None = None,
    parquet: str | os.PathLike[str] | None = None,
    task_seconds: float = 1.0,
) -> pandas.DataFrame:
    """Run a parameter sweep and return its table as a pandas DataFrame: a
    row per run (``run_id``, the parameters, the cycle, the kept figures,
    ``error`` for a run that failed), the table ``bondcell sweep`` writes.

    ``spec`` is a dict with the keys of a sweep TOML file (``{"model":
    PATH, "t_end": T, "grid": {PARAM: [values, ...]}}``, or a ``vehicle``
    / ``cell`` base with ``cycles``, ``list``, ``lhs``, ``keep``, and the
    run path as :func:`run_vehicle` takes it: ``solver``, ``step``,
    ``backend``, ``check_accuracy``), or the path of such a file.

    Without ``executor`` the runs go on ``threads`` threads here; ``csv``
    and ``parquet`` are written, and runs already in ``csv`` skipped. With
    an ``executor`` (any ``concurrent.futures.Executor``, or a
    ``dask.distributed.Client``) the runs go to it in tasks of at least
    ``task_seconds`` of work each (timed on a first run here), and the
    table assembled from the tasks' rows is the same as without it.
    """
    arg = _spec_arg(spec)
    if executor is None:
        columns, cells = _bondcell.sweep_local(
            arg,
            threads,
            None if csv is None else os.fspath(csv),
            None if parquet is None else os.fspath(parquet),
        )
        return _frame(columns, cells)
    if csv is not None or parquet is not None:
        raise UsageError("bondcell sweep: csv and parquet are written by a sweep on this machine (executor=None); write the returned DataFrame instead")
    if not (task_seconds > 0 and math.isfinite(task_seconds)):
        raise UsageError(f"bondcell sweep: task_seconds = {task_seconds}: a positive number of seconds")
    ids = _bondcell.sweep_plan(arg)
    rows: list[Any] = []
    start, size = _pilot(arg, len(ids), task_seconds, rows)
    futures = [executor.submit(_run_batch, arg, b, 1) for b in _batches(range(start, len(ids)), size)]
    for f in futures:
        rows.extend(f.result())
    columns, cells = _bondcell.sweep_assemble(arg, rows)
    return _frame(columns, cells)
