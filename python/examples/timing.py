#!/usr/bin/python3
"""What the Python bindings cost, against the command line, on figure8_flight (120 s at
50 Hz; docs/performance.md). Median wall time of 5 repeats each:
    PYTHONPATH=build/python /usr/bin/python3 python/examples/timing.py
"""
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np

import slung

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FILE = os.path.join(ROOT, "scenarios", "figure8_flight.yaml")
CLI = os.path.join(ROOT, "build", "slung")


class PD:
    """A Python controller: one call per control step."""

    def step(self, x, dt):
        ref = x["reference"]
        a = ref["ddr"] + 0.5 * (ref["r"] - x["p_N"]) + 1.0 * (ref["dr"] - x["v_N"])
        return 2.75 * (a - np.array([0.0, 0.0, 9.81]))


def median_time(f, n=5):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    s = slung.Scenario.load(FILE)
    out = tempfile.mkdtemp(prefix="slung_timing_")

    def step_all():
        sim = slung.Simulator(s)
        while not sim.done:
            sim.step()

    rows = [
        ("slung.run(s, log=False)", lambda: slung.run(s, log=False)),
        ("slung.run(s)  (log as NumPy)", lambda: slung.run(s)),
        ("Simulator.step() to the end", step_all),
        ("Simulator(controller=PD()).run()", lambda: slung.Simulator(s, controller=PD()).run(log=False)),
        ("slung.compare, 2 modes, threads=1", lambda: slung.compare(s, ["none", "zv+df+sigmoid"], threads=1)),
        ("slung.compare, 2 modes, threads=2", lambda: slung.compare(s, ["none", "zv+df+sigmoid"], threads=2)),
        ("CLI run --no-log (process)", lambda: subprocess.run([CLI, "run", FILE, "--no-log", "--out", out],
                                                              capture_output=True, check=True)),
        ("CLI run (log.csv)", lambda: subprocess.run([CLI, "run", FILE, "--out", out], capture_output=True, check=True)),
        ("CLI run --format csv,mcap", lambda: subprocess.run([CLI, "run", FILE, "--format", "csv,mcap", "--out", out],
                                                             capture_output=True, check=True)),
    ]
    for name, f in rows:
        print(f"{name:38s} {1000 * median_time(f):8.1f} ms")


if __name__ == "__main__":
    main()
