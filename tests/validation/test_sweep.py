#!/usr/bin/python3
"""slung sweep (issue #6), run by ctest:  /usr/bin/python3 tests/validation/test_sweep.py [Case.test]
Needs SLUNG_CLI in the environment; uses mpirun (Debian openmpi-bin) for the MPI cases."""
import csv
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
STEP = os.path.join(ROOT, "scenarios", "step.yaml")
VARY = ["--vary", "load.length=uniform(3.4,5.0)", "--vary", "damping.mode=choice(none,zv+df+sigmoid)",
        "--vary", "wind.mean=normal([1,0,0],[0.5,0.5,0])"]


def slung(*args, **kw):
    return subprocess.run([SLUNG, *args], capture_output=True, text=True, **kw)


def rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


class Base(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_sweep_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def out(self, name):
        return os.path.join(self.tmp, name)

    def ok(self, *args, **kw):
        r = slung(*args, **kw)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r

    def read(self, name):
        with open(os.path.join(self.out(name), "runs.csv"), "rb") as fh:
            return fh.read()


class Identical(Base):
    COMMON = ["sweep", STEP, "--runs", "12", "--seed", "3", "--set", "simulation.duration=20", *VARY]

    def test_threads_and_shards(self):
        self.ok(*self.COMMON, "--threads", "1", "--out", self.out("t1"))
        self.ok(*self.COMMON, "--threads", "2", "--out", self.out("t2"))
        for s in range(3):
            self.ok(*self.COMMON, "--shard", f"{s}/3", "--out", self.out("sh"))
        reference = self.read("t1")
        self.assertEqual(reference.count(b"\n"), 13)
        self.assertEqual(self.read("t2"), reference)
        self.assertEqual(self.read("sh"), reference)
        # a different seed gives different runs
        self.ok(*self.COMMON[:5], "4", *self.COMMON[6:], "--out", self.out("other"))
        self.assertNotEqual(self.read("other"), reference)

    def test_mpi_ranks(self):
        mpirun = shutil.which("mpirun")
        self.assertIsNotNone(mpirun, "mpirun is needed (Debian openmpi-bin)")
        self.ok(*self.COMMON, "--threads", "1", "--out", self.out("ref"))
        for np_ in (1, 2, 3):
            name = f"np{np_}"
            r = subprocess.run([mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(np_), SLUNG, *self.COMMON,
                                "--threads", "1", "--out", self.out(name)], capture_output=True, text=True, timeout=300)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertEqual(self.read(name), self.read("ref"), name)
            parts = os.listdir(os.path.join(self.out(name), "parts"))
            self.assertEqual(sum(p.startswith("rank") for p in parts), np_ if np_ > 1 else 0, parts)


class Distributions(Base):
    def test_sample_moments_and_ranges(self):
        n = 2000
        self.ok("sweep", STEP, "--runs", str(n), "--seed", "9", "--set", "simulation.duration=0.04",
                "--vary", "load.length=uniform(3.4,5.0)", "--vary", "load.mass=normal(0.25,0.03)",
                "--vary", "controller.rho=loguniform(0.1,10)", "--vary", "damping.mode=choice(none,zv,zv+df+sigmoid)",
                "--out", self.out("d"))
        r = rows(os.path.join(self.out("d"), "runs.csv"))
        self.assertEqual(len(r), n)
        L = [float(x["load.length"]) for x in r]
        m = [float(x["load.mass"]) for x in r]
        rho = [math.log(float(x["controller.rho"])) for x in r]
        modes = [x["damping.mode"] for x in r]
        mean = lambda v: sum(v) / len(v)
        var = lambda v: sum((x - mean(v)) ** 2 for x in v) / (len(v) - 1)
        # uniform(3.4, 5.0): mean 4.2, variance 1.6^2 / 12; within 4 standard errors
        self.assertTrue(all(3.4 <= x <= 5.0 for x in L))
        self.assertAlmostEqual(mean(L), 4.2, delta=4 * math.sqrt(1.6 ** 2 / 12 / n))
        self.assertAlmostEqual(var(L), 1.6 ** 2 / 12, delta=0.1 * 1.6 ** 2 / 12)
        # normal(0.25, 0.03)
        self.assertAlmostEqual(mean(m), 0.25, delta=4 * 0.03 / math.sqrt(n))
        self.assertAlmostEqual(math.sqrt(var(m)), 0.03, delta=0.1 * 0.03)
        # loguniform(0.1, 10): log uniform on [ln 0.1, ln 10]
        self.assertTrue(all(math.log(0.1) - 1e-12 <= x <= math.log(10) + 1e-12 for x in rho))
        self.assertAlmostEqual(mean(rho), 0.0, delta=4 * math.sqrt((2 * math.log(10)) ** 2 / 12 / n))
        # choice: each a third, within 4 binomial standard errors
        for c in ("none", "zv", "zv+df+sigmoid"):
            self.assertAlmostEqual(modes.count(c) / n, 1 / 3, delta=4 * math.sqrt(2 / 9 / n), msg=c)


class Robustness(Base):
    def test_resume_after_a_kill(self):
        # 400 runs of 60 s: about 3 s on 2 threads, so a kill after 0.6 s lands mid-way
        args = ["sweep", STEP, "--runs", "400", "--seed", "5", "--set", "simulation.duration=60", *VARY, "--threads", "2"]
        self.ok(*args, "--out", self.out("clean"))
        p = subprocess.Popen([SLUNG, *args, "--out", self.out("killed")], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        time.sleep(0.6)
        p.send_signal(signal.SIGKILL)
        p.wait()
        parts = os.path.join(self.out("killed"), "parts")
        done_before = sum(open(os.path.join(parts, f)).read().count("\n") for f in os.listdir(parts))
        self.assertGreater(done_before, 0)
        self.assertLess(done_before, 400, "the sweep finished before the kill: nothing was tested")
        self.assertFalse(os.path.exists(os.path.join(self.out("killed"), "runs.csv")))
        # without --resume the folder is refused
        r = slung(*args, "--out", self.out("killed"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("--resume", r.stderr)
        r = self.ok(*args, "--resume", "--out", self.out("killed"))
        self.assertIn("400 of 400", r.stdout)
        resumed = rows(os.path.join(self.out("killed"), "runs.csv"))
        self.assertEqual([int(x["index"]) for x in resumed], list(range(400)))  # complete, no duplicates
        self.assertEqual(self.read("killed"), self.read("clean"))
        # the rows already done were not run again: the resumed process ran only the rest
        ran = int(r.stdout.split()[0])
        self.assertLessEqual(ran, 400 - done_before + 2)  # (a row cut by the kill is redone)

    def test_failures_are_rows(self):
        r = self.ok("sweep", STEP, "--runs", "30", "--seed", "2", "--set", "simulation.duration=5",
                    "--vary", "load.mass=uniform(-0.2,0.3)", "--vary", "wind.mean=uniform([0,0,0],[30000,0,0])",
                    "--out", self.out("f"))
        table = rows(os.path.join(self.out("f"), "runs.csv"))
        status = [x["status"] for x in table]
        self.assertIn("invalid", status)
        self.assertIn("diverged", status)
        bad = [x for x in table if x["status"] == "invalid"][0]
        self.assertIn("load.mass", bad["reason"])
        with open(os.path.join(self.out("f"), "aggregate.json")) as fh:
            agg = json.load(fh)
        counts = agg["groups"]["all"]["status"]
        self.assertEqual(sum(counts.values()), 30)
        self.assertEqual(counts.get("invalid", 0), status.count("invalid"))
        self.assertIn("not completed", r.stdout)

    def test_only_reproduces_a_run_and_run_repeats_it(self):
        self.ok("sweep", STEP, "--runs", "6", "--seed", "8", "--set", "simulation.duration=15", *VARY, "--out", self.out("a"))
        r = self.ok("sweep", STEP, "--runs", "6", "--seed", "8", "--set", "simulation.duration=15", *VARY,
                    "--only", "4", "--out", self.out("a"))
        line = [l for l in r.stdout.splitlines() if l.startswith("run 4:")][0]
        sets = line.split(": ", 1)[1].split()
        self.ok("run", STEP, "--set", "simulation.duration=15", *sets, "--out", self.out("single"))
        single = json.load(open(os.path.join(self.out("single"), "summary.json")))
        row = [x for x in rows(os.path.join(self.out("a"), "runs.csv")) if x["index"] == "4"][0]
        for key in ("tracking_error_mean_m", "swing_peak_deg", "swing_rms_deg"):
            self.assertEqual(float(row[key]), single[key], key)

    def test_bad_specs_are_rejected(self):
        for spec, fragment in [("load.colour=uniform(1,2)", "unknown field 'load.colour'"),
                               ("load.length=gauss(1,2)", "unknown distribution 'gauss'"),
                               ("load.length=uniform(5,3)", "min = 5 is greater than max = 3"),
                               ("load.length=normal(1,-2)", "sigma = -2 must be >= 0"),
                               ("load.length=loguniform(0,2)", "loguniform needs min > 0"),
                               ("load.length=uniform(1)", "takes 2 arguments"),
                               ("load.length", "expected PATH=DIST(ARGS)")]:
            r = slung("sweep", STEP, "--vary", spec, "--out", self.out("bad"))
            self.assertEqual(r.returncode, 2, spec + r.stderr)
            self.assertIn(fragment, r.stderr, spec)
            self.assertEqual(r.stderr.count("\n"), 1, r.stderr)
            self.assertFalse(os.path.exists(self.out("bad")), spec)
        r = slung("sweep", STEP, "--grid", "load.length=3.4", "--out", self.out("bad"))
        self.assertEqual(r.returncode, 2)
        self.assertIn("expected a non-empty list", r.stderr)


class Grid(Base):
    def test_grid_crosses_values(self):
        self.ok("sweep", STEP, "--runs", "2", "--set", "simulation.duration=2", "--grid", "load.length=[3.4,4.2,5.0]",
                "--grid", "damping.mode=[none,zv]", "--out", self.out("g"))
        r = rows(os.path.join(self.out("g"), "runs.csv"))
        self.assertEqual(len(r), 12)
        pairs = {(x["load.length"], x["damping.mode"]) for x in r}
        self.assertEqual(len(pairs), 6)


if __name__ == "__main__":
    unittest.main(verbosity=2)
