"""A run's recorded columns with its JSON summary."""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import pandas
    import polars


class Result:
    """The columns of a run, each a read-only float64 numpy array named as
    in the command line's CSV (``t`` first, SI units), and the run's JSON
    summary as the command line's ``--json`` prints it.

    ``result["v_kmh"]`` is one column, ``result.names`` their order,
    ``len(result)`` the number of samples.
    """

    __slots__ = ("_columns", "_names", "_summary")

    def __init__(self, names: list[str], buffer: bytes, rows: int, summary: str) -> None:
        data = np.frombuffer(buffer, dtype=np.float64)
        table = data.reshape(len(names), rows) if names else data.reshape(0, rows)
        self._names = list(names)
        self._columns = {n: table[i] for i, n in enumerate(self._names)}
        self._summary: dict[str, Any] = json.loads(summary)

    @property
    def names(self) -> list[str]:
        """Column names, in the CSV's order."""
        return list(self._names)

    @property
    def columns(self) -> dict[str, npt.NDArray[np.float64]]:
        """Every column by name, in the CSV's order."""
        return dict(self._columns)

    @property
    def summary(self) -> dict[str, Any]:
        """The JSON summary of the run, as a dict."""
        return self._summary

    def __getitem__(self, name: str) -> npt.NDArray[np.float64]:
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError(
                f"no column {name!r} (columns: {', '.join(self._names)})"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._columns

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._columns["t"]) if "t" in self._columns else 0

    def __repr__(self) -> str:
        shown = ", ".join(self._names[:6]) + (", ..." if len(self._names) > 6 else "")
        return f"<bondcell.Result: {len(self)} samples of {len(self._names)} columns ({shown})>"

    def to_pandas(self) -> pandas.DataFrame:
        """The columns as a pandas DataFrame (copies)."""
        import pandas

        return pandas.DataFrame({n: np.array(c) for n, c in self._columns.items()})

    def to_polars(self) -> polars.DataFrame:
        """The columns as a polars DataFrame; needs polars installed."""
        try:
            import polars
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Result.to_polars needs polars: pip install polars") from e
        return polars.DataFrame({n: np.array(c) for n, c in self._columns.items()})

    def __reduce__(self) -> tuple[Any, ...]:
        table = np.stack([self._columns[n] for n in self._names]) if self._names else np.zeros((0, 0))
        return (
            Result,
            (self._names, table.tobytes(), table.shape[1], json.dumps(self._summary)),
        )
