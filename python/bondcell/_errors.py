"""The exceptions of bondcell, each with the place of the problem.

Every error bondcell raises is a :class:`bondcell.Error`; those about
values a caller passed in are also :class:`ValueError`. They pickle (a
sweep on Dask sends them back from its workers).
"""

from __future__ import annotations

from typing import Any


class Error(Exception):
    """Base class of every bondcell error; ``str(e)`` is the message the
    command line prints."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def _fields(self) -> dict[str, Any]:
        return {}

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self.message, self._fields()))


def _rebuild(cls: type[Error], message: str, fields: dict[str, Any]) -> Error:
    return cls(message, **fields)


class ModelError(Error):
    """A model text that does not load, or a model without state equations
    (a causality problem): ``file``, ``line`` and ``column`` (from 1) of the
    first error, its ``reason`` in one line, and every diagnostic as a dict
    (``severity``, ``message``, ``line``, ``column``, ``label``, ``notes``,
    ``rendered``)."""

    def __init__(
        self,
        message: str,
        file: str = "",
        line: int | None = None,
        column: int | None = None,
        reason: str = "",
        diagnostics: list[dict[str, Any]] | None = None,
    ) -> None:
        super().__init__(message)
        self.file = file
        self.line = line
        self.column = column
        self.reason = reason
        self.diagnostics = list(diagnostics or [])

    def _fields(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "line": self.line,
            "column": self.column,
            "reason": self.reason,
            "diagnostics": self.diagnostics,
        }


class SpecError(Error, ValueError):
    """A vehicle or cell data file, or an override, that bondcell refuses
    (an unknown key, a unit it cannot parse or that does not fit, a value
    the physics does not allow): the first problem's ``file``, ``line``,
    ``column`` (None for an override), ``key`` path, ``override``
    (``PATH=VALUE``, when the problem is in one) and ``reason``; every
    problem in ``errors``."""

    def __init__(
        self,
        message: str,
        file: str = "",
        line: int | None = None,
        column: int | None = None,
        key: str = "",
        override: str | None = None,
        reason: str = "",
        errors: list[dict[str, Any]] | None = None,
    ) -> None:
        super().__init__(message)
        self.file = file
        self.line = line
        self.column = column
        self.key = key
        self.override = override
        self.reason = reason
        self.errors = list(errors or [])

    def _fields(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "line": self.line,
            "column": self.column,
            "key": self.key,
            "override": self.override,
            "reason": self.reason,
            "errors": self.errors,
        }


class UsageError(Error, ValueError):
    """A setting that does not apply or cannot be: a parameter, input or
    state the model does not have, a value that is not finite, a solver
    option of another solver, a cycle that is neither standard nor a file,
    a file that cannot be read (the command line's exit 2)."""


class RunError(Error):
    """A run that could not finish: the integration failed, a vehicle could
    not follow its cycle (the command line's exit 1)."""
