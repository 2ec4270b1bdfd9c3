"""Benchmarks, as ratios measured in one run (medians and spread printed):
behind the `heavy` marker, run with `pytest -m heavy -s python/tests` (or
`BONDCELL_HEAVY=1 cargo test --test python -- --nocapture`).

- the Python overhead of a UDDS vehicle run: at most 5 % of the run
  inside Rust;
- run_many on this machine's cores against a serial loop: at least 1.6x
  on 2 cores;
- a 1,000-run sweep (vehicle mass x cell inertia x gains, UDDS on the
  cell) on a 2-worker Dask LocalCluster: the same table as the serial
  sweep, and again with a worker killed mid-sweep (Dask reruns its tasks;
  every row once).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import threading
import time
from typing import Any

import pytest

import bondcell

pytestmark = pytest.mark.heavy


def spread(xs: list[float]) -> str:
    return f"median {statistics.median(xs):.4f} s, min {min(xs):.4f}, max {max(xs):.4f}, n={len(xs)}"


def test_python_overhead_of_a_udds_vehicle_run() -> None:
    car = bondcell.Vehicle()
    bondcell.run_vehicle(car, "udds")  # warm: cycle tables, native code
    rust, python = [], []
    for _ in range(100):
        # Interleaved, so that load on the machine hits both alike (a
        # run is about 20 ms: many pairs).
        rust.extend(bondcell._bondcell._time_vehicle_run(car._inner, "udds", 1))
        start = time.perf_counter()
        r = bondcell.run_vehicle(car, "udds")
        python.append(time.perf_counter() - start)
        assert len(r) > 13000
    overhead = statistics.median(python) / statistics.median(rust) - 1.0
    pairs = sorted(p - r for p, r in zip(python, rust))
    print(f"\nUDDS vehicle run: Rust {spread(rust)}; from Python {spread(python)}; "
          f"overhead {100 * overhead:.2f} % (ratio of medians; per pair median "
          f"{1e3 * statistics.median(pairs):+.3f} ms, quartiles {1e3 * pairs[len(pairs) // 4]:+.3f}, "
          f"{1e3 * pairs[3 * len(pairs) // 4]:+.3f} ms)")
    assert overhead <= 0.05


#: A CPU-bound loop for a process of its own: what two cores give two
#: independent processes, beside run_many's ratio (other builds on a
#: shared machine take cores too).
SPIN = "x = 0\nfor i in range(4_000_000):\n    x += i * i\n"


def machine_parallelism() -> float:
    """Two spins one after the other against the same two at once."""
    cmd = [sys.executable, "-c", SPIN]
    start = time.perf_counter()
    subprocess.run(cmd, check=True)
    subprocess.run(cmd, check=True)
    one_by_one = time.perf_counter() - start
    start = time.perf_counter()
    procs = [subprocess.Popen(cmd) for _ in range(2)]
    for p in procs:
        assert p.wait() == 0
    return one_by_one / (time.perf_counter() - start)


def test_run_many_against_a_serial_loop() -> None:
    jobs: list[dict[str, Any]] = [
        {"vehicle": None, "cycle": "udds", "set": {"vehicle.test_mass": f"{1200 + 20 * i} kg"}}
        for i in range(16)
    ]
    cars = [bondcell.Vehicle().set("vehicle.test_mass", f"{1200 + 20 * i} kg") for i in range(16)]
    bondcell.run_many(jobs)  # warm: each mass's native code compiled and cached
    serial, parallel, control = [], [], []
    for k in range(5):
        # Interleaved, each first in turn, so that load on the machine
        # and a warm cache hit both alike.
        def loop() -> list[Any]:
            start = time.perf_counter()
            out = [bondcell.run_vehicle(c, "udds").summary for c in cars]
            serial.append(time.perf_counter() - start)
            return out

        def many() -> list[Any]:
            start = time.perf_counter()
            out = bondcell.run_many(jobs)
            parallel.append(time.perf_counter() - start)
            return out

        if k % 2 == 0:
            a, b = loop(), many()
        else:
            b, a = many(), loop()
        assert a == b
        control.append(machine_parallelism())
    ratio = statistics.median(serial) / statistics.median(parallel)
    ratios = sorted(s / p for s, p in zip(serial, parallel))
    print(f"\n{len(jobs)} UDDS runs on {os.cpu_count()} cores: serial loop {spread(serial)}; "
          f"run_many {spread(parallel)}; throughput {ratio:.2f}x (median of medians; "
          f"per repeat {', '.join(f'{r:.2f}' for r in ratios)}); two independent CPU-bound "
          f"processes at once: {statistics.median(control):.2f}x (per repeat "
          f"{', '.join(f'{r:.2f}' for r in sorted(control))}); load average {os.getloadavg()[0]:.2f}")
    assert ratio >= 1.6


def hev_on_cell(runs: int) -> dict[str, Any]:
    """Vehicle mass x cell inertia x the virtual vehicle's gains (LHS),
    UDDS on the cell."""
    masses = [f"{1100 + 50 * i} kg" for i in range(10)]
    inertias = [f"{0.2 + 0.05 * i:.2f} kg m^2" for i in range(10)]
    return {
        "vehicle": "vehicles/paper_hev.toml",
        "cell": "cells/paper_cell.toml",
        "cycle": "udds",
        "keep": ["max_speed_error_kmh", "rms_torque_error_nm", "energy_j.returned_to_grid",
                 "cell_limits.tripped"],
        "grid": {"vehicle.test_mass": masses, "cell.inertia": inertias},
        "lhs": {"samples": runs // 100, "seed": 2026,
                "ranges": {"cell.controller.kp": [25, 100], "cell.controller.ki": [1000, 5000]}},
    }


def test_thousand_run_sweep_on_dask_equals_serial_and_survives_a_killed_worker() -> None:
    distributed = pytest.importorskip("distributed")
    runs = int(os.environ.get("BONDCELL_SWEEP_RUNS", "1000"))
    spec = hev_on_cell(runs)
    start = time.perf_counter()
    serial = bondcell.sweep(spec)
    took_serial = time.perf_counter() - start
    assert len(serial) == runs and serial["error"].isna().all()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as cluster:
        with distributed.Client(cluster) as client:
            start = time.perf_counter()
            on_dask = bondcell.sweep(spec, client)
            took_dask = time.perf_counter() - start
            assert on_dask.equals(serial)

            # Again, killing a worker's process once tasks are under way.
            killed: list[str] = []

            def kill_one() -> None:
                time.sleep(max(5.0, took_dask / 4))
                workers = client.scheduler_info()["workers"]
                addr, info = next(iter(workers.items()))
                pid = client.run(os.getpid, workers=[addr])[addr]
                os.kill(pid, 9)
                killed.append(f"{addr} (pid {pid})")

            t = threading.Thread(target=kill_one)
            t.start()
            start = time.perf_counter()
            again = bondcell.sweep(spec, client)
            took_again = time.perf_counter() - start
            t.join()
            assert killed, "no worker was killed"
            assert again.equals(serial)
            assert again["run_id"].is_unique and len(again) == runs
    print(f"\n{runs}-run cell sweep: serial (threads) {took_serial:.1f} s; "
          f"Dask LocalCluster 2 workers {took_dask:.1f} s; with {killed[0]} killed {took_again:.1f} s; "
          "tables equal")
