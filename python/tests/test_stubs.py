"""The type stubs: mypy's stubtest finds them equal to the package as it
runs, and mypy accepts a typed use of the public API."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import bondcell


def test_stubtest_finds_the_stubs_equal_to_the_runtime() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "bondcell", "--ignore-missing-stub"],
        capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_package_is_typed() -> None:
    assert (Path(bondcell.__file__).parent / "py.typed").is_file()
    assert (Path(bondcell.__file__).parent / "_bondcell.pyi").is_file()


def test_mypy_checks_a_use_of_the_api(tmp_path: Path) -> None:
    use = tmp_path / "use.py"
    use.write_text(
        "import bondcell\n"
        "m = bondcell.Model.load('models/reference/dc_motor.bg')\n"
        "r = m.simulate(1.0, params={'k': 0.2})\n"
        "x: float = float(r['J.p'][-1])\n"
        "car = bondcell.Vehicle().set('road_load.a', '24.153 lbf')\n"
        "s: dict[str, object] = bondcell.run_vehicle(car, 'udds').summary\n"
        "bad: int = r.summary\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", str(use)],
        capture_output=True, text=True,
    )
    # The one wrong line is found, and nothing else.
    assert "use.py:7" in proc.stdout, proc.stdout
    assert proc.stdout.count("error:") == 1, proc.stdout
