"""Shared fixtures: the repository root as working directory (models and
data files by the paths the command line takes), and the command line
itself, to compare with."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `bondcell` binary: BONDCELL_BIN (cargo test sets it), else
    built here."""
    given = os.environ.get("BONDCELL_BIN")
    if given:
        return Path(given)
    subprocess.run(["cargo", "build", "-q", "--bin", "bondcell"], cwd=ROOT, check=True)
    return ROOT / "target" / "debug" / "bondcell"


def run_cli(cli: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(cli), *args], cwd=ROOT, capture_output=True, text=True)


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """A CSV of the command line: its header and its numbers (Rust writes
    each float in the shortest text that reads back to the same bits)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


def assert_same_bits(result: Any, path: Path) -> None:
    names, data = read_csv(path)
    assert result.names == names
    for i, n in enumerate(names):
        assert np.array_equal(data[:, i].view(np.uint64), result[n].view(np.uint64)), n


def cli_json(proc: subprocess.CompletedProcess[str]) -> Any:
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)
