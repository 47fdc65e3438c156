#!/usr/bin/python3
"""Figures, report, PSD helper and MATLAB export (issue #5), run by ctest:
    /usr/bin/python3 tests/validation/test_plots.py [TestCase.test_name]
Needs SLUNG_CLI (the slung binary) in the environment."""
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import psd  # noqa: E402

SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
STEP = os.path.join(ROOT, "scenarios", "step.yaml")
DAMPED = os.path.join(ROOT, "scenarios", "step_damped.yaml")

RUN_FIGURES = ["fig05_distance", "fig06_tracking_error", "fig07_wind_estimate", "fig08_load_angles",
               "fig12_reference_speed", "fig15_schedule", "fig19_path_ne"]
STATIC_FIGURES = ["fig04_reference_model", "fig09_shaper_impulses", "fig10_shaped_step", "fig13_sigmoid"]
TALL = {"fig04_reference_model", "fig08_load_angles", "compare_fig08_load_angles", "swing_estimate"}


def slung(*args):
    return subprocess.run([SLUNG, *args], capture_output=True, text=True)


def png_size(path):
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


class Base(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_plot_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def ok(self, *args):
        r = slung(*args)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r

    def expect_figures(self, fig_dir, names):
        for name in names:
            path = os.path.join(fig_dir, name + ".png")
            self.assertTrue(os.path.isfile(path), path)
            self.assertGreater(os.path.getsize(path), 5000, path)
            # 8 x 4.5 in or 8 x 7 in at 100 dpi
            self.assertEqual(png_size(path), (800, 700) if name in TALL else (800, 450), name)


class PlotTest(Base):
    def test_run_figures(self):
        out = os.path.join(self.tmp, "run")
        self.ok("run", STEP, "--set", "simulation.duration=15", "--out", out)
        r = self.ok("plot", out, "--pdf")
        self.assertIn("wrote 11 figures", r.stdout)
        self.expect_figures(os.path.join(out, "figures"), RUN_FIGURES + STATIC_FIGURES)
        self.assertTrue(os.path.isfile(os.path.join(out, "figures", "fig06_tracking_error.pdf")))
        self.assertTrue(os.path.isfile(os.path.join(out, "index.html")))

    def test_a_run_on_the_swing_estimator_draws_it_against_the_truth(self):
        # issue 13: only a run that flew on the estimator gets the figure
        out = os.path.join(self.tmp, "est")
        self.ok("run", STEP, "--set", "simulation.duration=15", "--set", "estimator.type=imu",
                "--set", "estimator.identify=true", "--out", out)
        r = self.ok("plot", out)
        self.assertIn("wrote 12 figures", r.stdout)
        self.expect_figures(os.path.join(out, "figures"), ["swing_estimate"])

    def test_compare_figures_and_report_in_a_browser(self):
        root = os.path.join(self.tmp, "results")
        self.ok("compare", DAMPED, "--modes", "none,zv+df+sigmoid", "--set", "simulation.duration=45",
                "--out", os.path.join(root, "cmp"))
        self.ok("run", STEP, "--set", "simulation.duration=10", "--out", os.path.join(root, "step"))
        report = os.path.join(self.tmp, "report")
        self.ok("plot", root, "--out", report)
        self.expect_figures(os.path.join(report, "cmp", "figures"), ["compare_" + n for n in RUN_FIGURES] + STATIC_FIGURES)
        self.expect_figures(os.path.join(report, "step", "figures"), RUN_FIGURES)
        index = os.path.join(report, "index.html")
        with open(index) as fh:
            page = fh.read()
        self.assertNotIn("http://", page.replace("http://www.w3.org", ""))  # self-contained
        self.assertIn("zv+df+sigmoid", page)          # the compare table
        self.assertIn("load:", page)                  # scenario parameters
        self.assertIn("slung 0.1.0", page)
        n_images = page.count("<img ")
        self.assertEqual(n_images, 22)
        # a real browser renders it and every image decodes
        chromium = shutil.which("chromium")
        self.assertIsNotNone(chromium, "chromium is needed (Debian package chromium)")
        url = "file://" + index
        base = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
        dom = subprocess.run(base + ["--virtual-time-budget=10000", "--dump-dom", url],
                             capture_output=True, text=True, timeout=120)
        self.assertIn(f'data-images-loaded="{n_images}/{n_images}"', dom.stdout)
        shot = os.path.join(self.tmp, "index.png")
        subprocess.run(base + ["--window-size=1280,1600", f"--screenshot={shot}", url],
                       capture_output=True, timeout=120)
        self.assertEqual(png_size(shot), (1280, 1600))
        self.assertGreater(os.path.getsize(shot), 20000)

    def test_bad_directories(self):
        for args, fragment in [
            (["plot", os.path.join(self.tmp, "missing")], "not a directory"),
            (["plot", self.tmp], "no slung output found"),
        ]:
            r = slung(*args)
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertIn(fragment, r.stderr)
            self.assertEqual(r.stderr.count("\n"), 1, r.stderr)
        nolog = os.path.join(self.tmp, "nolog")
        self.ok("run", STEP, "--no-log", "--set", "simulation.duration=2", "--out", nolog)
        r = slung("plot", nolog)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no log.csv to plot", r.stderr)
        # a corrupt log is reported by the plotting script, also with exit code 2
        broken = os.path.join(self.tmp, "broken")
        self.ok("run", STEP, "--set", "simulation.duration=2", "--out", broken)
        with open(os.path.join(broken, "log.csv"), "w") as fh:
            fh.write("garbage\n")
        r = slung("plot", broken)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("not a slung log", r.stderr)


class PsdTest(Base):
    def test_welch_of_a_sine(self):
        fs, A, f0 = 50.0, 0.3, 0.2432
        t = np.arange(0, 120, 1 / fs)
        f, P = psd.welch(A * np.sin(2 * math.pi * f0 * t), fs)
        self.assertAlmostEqual(psd.peak_frequency(f, P), f0, delta=0.002 * f0)
        # power A^2 / 2 around the peak (Parseval); the Hann leakage outside +-0.1 Hz is < 1e-3
        self.assertAlmostEqual(psd.band_power(f, P, f0 - 0.1, f0 + 0.1), A * A / 2, delta=0.01 * A * A / 2)
        self.assertAlmostEqual(np.trapz(P, f), A * A / 2, delta=0.005 * A * A / 2)

    def test_pendulum_frequency_from_a_swing_log(self):
        # undamped swing (d = 0) at hover, 10 deg initial swing, 120 s at 50 Hz
        out = os.path.join(self.tmp, "swing")
        self.ok("run", STEP, "--set", "load.damping=0", "--set", "wind.mean=[0,0,0]", "--set", "mission.step=[0,0,0]",
                "--set", "simulation.duration=120", "--set", "simulation.initial.load_angles_deg=[0,10]",
                "--out", out)
        log = np.genfromtxt(os.path.join(out, "log.csv"), delimiter=",", names=True)
        fs = 1.0 / (log["t_s"][1] - log["t_s"][0])
        f, P = psd.welch(log["theta_L_rad"], fs)
        fn = math.sqrt(9.81 / 4.2) / (2 * math.pi)
        self.assertAlmostEqual(psd.peak_frequency(f, P, fmin=0.05), fn, delta=0.02 * fn)


class MatTest(Base):
    def test_mat_round_trip(self):
        import scipy.io
        out = os.path.join(self.tmp, "mat")
        r = self.ok("run", STEP, "--format", "both", "--set", "simulation.duration=8", "--out", out)
        self.assertIn("log.mat", r.stdout)
        mat = scipy.io.loadmat(os.path.join(out, "log.mat"))
        csv = np.genfromtxt(os.path.join(out, "log.csv"), delimiter=",", names=True)
        names = [k for k in mat if not k.startswith("__")]
        self.assertEqual(sorted(names), sorted(csv.dtype.names))
        for name in csv.dtype.names:
            self.assertEqual(mat[name].shape, (len(csv), 1), name)
            # the CSV holds shortest round-trip decimals: the values are identical
            np.testing.assert_array_equal(mat[name][:, 0], csv[name], err_msg=name)
        only = os.path.join(self.tmp, "matonly")
        self.ok("run", STEP, "--format", "mat", "--set", "simulation.duration=1", "--out", only)
        self.assertFalse(os.path.exists(os.path.join(only, "log.csv")))
        self.assertTrue(os.path.exists(os.path.join(only, "log.mat")))
        r = slung("run", STEP, "--format", "xlsx", "--out", os.path.join(self.tmp, "x"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("'xlsx' is not a log format (a comma list of csv, mat, mcap; or both)", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
