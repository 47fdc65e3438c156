#!/usr/bin/python3
"""Issue 13's robustness target: no run with the swing estimator diverges over a 200-run
sweep of cable length, payload mass, wind and gust seed. Each scenario flies on the
estimate (estimator.type imu, encoders unread) with the cable and the payload identified
(estimator.identify), while the controllers, the damping and the estimator are configured
for the nominal 4.2 m and 0.25 kg: the true cable is drawn in 3.36-5.04 m (+-20 %), the
payload in 0.15-0.4 kg (-40 % .. +60 %), the mean wind in +-4 m/s north and east, and the
sensor and gust seeds per run (slung sweep derives them from the campaign seed).

"Diverges" is read from the run and from the estimate: every run completes (no runaway
state, tracking error or wind estimate: slung's own divergence checks), and the estimate's
error after the first 5 s stays bounded. A filter that diverges runs to the edge of its
state (|n_h| -> 1, an error of tens of degrees held) or to NaN; the bounds below are above
the worst run measured (seed 13) and far below that:

    scenario        error RMS: median / p95 / max   error max: median / p95 / max
    step_flight     0.99 / 2.05 / 4.50 deg           4.23 / 8.30 / 11.75 deg
    figure8_flight  0.47 / 0.72 / 1.06 deg           1.59 / 2.55 / 3.44 deg

The largest errors are in the step's first swing (up to 40 deg) with a light payload and
the cable 20 % longer than believed: the filter believes the configured cable and payload
until the identified ones are trusted (docs/estimation.md). Needs SLUNG_CLI."""
import csv
import math
import os
import subprocess
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))


def sweep(scenario, out):
    args = [SLUNG, "sweep", os.path.join(ROOT, "scenarios", scenario), "--runs", "200", "--seed", "13",
            "--set", "estimator.type=imu", "--set", "estimator.identify=true",
            "--set", "controller.model.load_length=4.2", "--set", "controller.model.load_mass=0.25",
            "--vary", "load.length=uniform(3.36,5.04)", "--vary", "load.mass=uniform(0.15,0.4)",
            "--vary", "wind.velocity=uniform([-4,-4,0],[4,4,0])", "--quiet", "--out", out]
    r = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    with open(os.path.join(out, "runs.csv")) as fh:
        return list(csv.DictReader(fh))


class EstimatorSweep(unittest.TestCase):
    def check(self, scenario, rms_bound, max_bound):
        with tempfile.TemporaryDirectory(prefix="slung_est_sweep_") as tmp:
            rows = sweep(scenario, tmp)
        self.assertEqual(len(rows), 200)
        for r in rows:
            with self.subTest(run=r["index"]):
                self.assertEqual(r["status"], "completed", r["reason"])
                rms, worst = float(r["estimate_error_rms_deg"]), float(r["estimate_error_max_deg"])
                self.assertTrue(math.isfinite(rms) and math.isfinite(worst))
                self.assertLess(rms, rms_bound)
                self.assertLess(worst, max_bound)
        # the sweep reached what it says: cables and payloads on both sides of the nominal
        lengths = [float(r["load.length"]) for r in rows]
        masses = [float(r["load.mass"]) for r in rows]
        self.assertLess(min(lengths), 3.5)
        self.assertGreater(max(lengths), 4.9)
        self.assertLess(min(masses), 0.17)
        self.assertGreater(max(masses), 0.38)

    def test_step_flight(self):
        self.check("step_flight.yaml", 6.0, 20.0)

    def test_figure8_flight(self):
        self.check("figure8_flight.yaml", 2.0, 6.0)


if __name__ == "__main__":
    unittest.main()
