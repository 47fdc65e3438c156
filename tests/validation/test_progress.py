#!/usr/bin/python3
"""Progress and feedback on long work (issue #14): a progress line on a terminal (a pseudo
terminal here) for sweep, compare, long runs and fly, none when not on a terminal or with
--quiet; warnings before a huge log or a sweep of hours; --best; heat maps of two-parameter
grids. Needs SLUNG_CLI."""
import csv
import json
import os
import pty
import re
import select
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from netutil import free_port  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
SC = os.path.join(ROOT, "scenarios")
PROGRESS = re.compile(r"\r(\w+)[^\r\n]*: [\d.]+/[\d.]+ (runs|s) \(\d+ %\)")


def on_terminal(args, timeout=120):
    """Run with stdout and stderr on a pseudo terminal; (exit status, what it printed)."""
    master, slave = pty.openpty()
    p = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    out, t0 = b"", time.time()
    while True:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                chunk = os.read(master, 65536)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            out += chunk
        elif p.poll() is not None:
            break
        if time.time() - t0 > timeout:
            p.kill()
            break
    p.wait()
    os.close(master)
    return p.returncode, out.decode(errors="replace")


def piped(args):
    return subprocess.run(args, capture_output=True, text=True, timeout=300)


class Base(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_progress_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def out(self, name):
        return os.path.join(self.tmp, name)

    def assert_progress(self, text, label, unit, final):
        lines = [m for m in PROGRESS.finditer(text)]
        self.assertTrue(lines, repr(text[-500:]))
        self.assertTrue(all(m.group(2) == unit for m in lines))
        self.assertTrue(any(m.group(1) == label for m in lines), repr(text[-500:]))
        # the last line drawn is the finished one, with its rate and the time left
        last = text[text.rfind("\r" + label):].split("\n")[0]
        self.assertIn(final, last)
        self.assertRegex(last, r"left")


class Progress(Base):
    def test_sweep_shows_runs_done_rate_and_time_left_on_a_terminal_only(self):
        args = [SLUNG, "sweep", os.path.join(SC, "step_flight.yaml"), "--runs", "6", "--threads", "2",
                "--set", "simulation.duration=20"]
        rc, text = on_terminal(args + ["--out", self.out("tty")])
        self.assertEqual(rc, 0, text)
        self.assert_progress(text, "sweep", "runs", "6/6 runs (100 %)")
        self.assertRegex(text, r"[\d.]+ runs/s, 0:00 left")
        r = piped(args + ["--out", self.out("pipe")])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stderr, "")  # not a terminal: nothing but the result
        self.assertNotIn("\r", r.stdout)
        rc, text = on_terminal(args + ["--quiet", "--out", self.out("quiet")])
        self.assertEqual(rc, 0, text)
        self.assertIsNone(PROGRESS.search(text))
        # the same rows whether or not progress was drawn
        with open(os.path.join(self.out("tty"), "runs.csv")) as a, open(os.path.join(self.out("pipe"), "runs.csv")) as b:
            self.assertEqual(a.read(), b.read())

    def test_compare_counts_its_runs(self):
        rc, text = on_terminal([SLUNG, "compare", os.path.join(SC, "step.yaml"), "--modes", "none,zv,zv+df",
                                "--out", self.out("c")])
        self.assertEqual(rc, 0, text)
        self.assert_progress(text, "compare", "runs", "3/3 runs (100 %)")
        rc, text = on_terminal([SLUNG, "compare", os.path.join(SC, "step.yaml"), "--modes", "none,zv", "-q",
                                "--out", self.out("q")])
        self.assertIsNone(PROGRESS.search(text))

    def test_a_long_run_shows_simulated_time_and_a_short_one_does_not(self):
        # 8000 simulated seconds of step_flight take several seconds here (over the 3 s at
        # which a run gets a progress line); 60 s take a fraction of one
        rc, text = on_terminal([SLUNG, "run", os.path.join(SC, "step_flight.yaml"), "--set",
                                "simulation.duration=8000", "--no-log", "--out", self.out("long")])
        self.assertEqual(rc, 0, text)
        self.assert_progress(text, "run", "s", "/8000.0 s")
        self.assertRegex(text, r"x real time")
        rc, text = on_terminal([SLUNG, "run", os.path.join(SC, "step.yaml"), "--out", self.out("short")])
        self.assertEqual(rc, 0, text)
        self.assertIsNone(PROGRESS.search(text))

    def test_fly_shows_flight_time_waypoint_and_swing(self):
        scenario = os.path.join(SC, "step_flight.yaml")
        port = free_port()
        sitl = subprocess.Popen([SLUNG, "sitl", scenario, "--listen", f"udp:127.0.0.1:{port}", "--speedup", "10",
                                 "--duration", "8"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            self.assertIn("sitl:", sitl.stdout.readline())
            rc, text = on_terminal([SLUNG, "fly", scenario, "--connect", f"udp:127.0.0.1:{port}", "--speedup", "10",
                                    "--duration", "6", "--out", self.out("fly")])
        finally:
            sitl.kill()
            sitl.wait()
        self.assertEqual(rc, 0, text)
        self.assert_progress(text, "fly", "s", "/6.0 s")
        self.assertRegex(text, r"waypoint 1/1, swing [\d.]+ deg")
        # no vehicle at all: the line says what fly waits for, until the start timeout
        rc, text = on_terminal([SLUNG, "fly", scenario, "--connect", f"udp:127.0.0.1:{free_port()}",
                                "--start-timeout", "1.5", "--out", self.out("nobody")])
        self.assertEqual(rc, 3, text)
        self.assertRegex(text, r"\rfly: waiting for the vehicle: [\d.]+/1.5 s \(\d+ %\).*, refused: no heartbeat")


class Warnings(Base):
    def first_stderr_line(self, args):
        """Start the command, read its first line on stderr, and stop it there."""
        p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            return p.stderr.readline()
        finally:
            p.kill()
            p.wait()

    def test_a_log_of_many_gigabytes_is_warned_of_before_the_run(self):
        line = self.first_stderr_line([SLUNG, "run", os.path.join(SC, "step.yaml"), "--set",
                                       "simulation.duration=40000", "--out", self.out("w")])
        self.assertRegex(line, r"^slung: warning: step: the log will take about [\d.]+ GB \(2000001 rows")
        self.assertIn("--no-log", line)

    def test_a_log_larger_than_the_disk_can_take_is_refused_and_nothing_is_written(self):
        r = piped([SLUNG, "run", os.path.join(SC, "step.yaml"), "--set", "simulation.duration=1e6", "--set", "simulation.control_rate=1000",
                   "--out", self.out("big")])
        self.assertEqual(r.returncode, 2)
        self.assertRegex(r.stderr, r"the log would take about [\d.e+]+ GB .*more than the \d+ MB free in ")
        self.assertFalse(os.path.exists(self.out("big")))
        r = piped([SLUNG, "compare", os.path.join(SC, "step.yaml"), "--modes", "none", "--set",
                   "simulation.duration=1e6", "--set", "simulation.control_rate=1000", "--out", self.out("bigc")])
        self.assertEqual(r.returncode, 2)
        self.assertFalse(os.path.exists(self.out("bigc")))

    def test_a_sweep_of_hours_is_warned_of_before_it_runs(self):
        line = self.first_stderr_line([SLUNG, "sweep", os.path.join(SC, "step_flight.yaml"), "--runs", "200000",
                                       "--threads", "2", "--out", self.out("s")])
        self.assertRegex(line, r"^slung: warning: this sweep will take about \d+:\d\d:\d\d \(200000 runs of about")
        self.assertIn("--shard or mpirun", line)


class Best(Base):
    def sweep(self, out, *extra):
        r = piped([SLUNG, "sweep", os.path.join(SC, "step.yaml"), "--runs", "2", "--set", "damping.mode=zv+df",
                   "--set", "simulation.duration=45", "--grid", "damping.feedback_gain=[0.2,0.325,0.45]",
                   "--grid", "damping.feedback_delay=[0.8,1.0]", "--vary", "load.length=uniform(3.8,4.6)",
                   *extra, "--out", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        return r

    def test_best_ranks_printed_and_saved_and_the_heat_maps_are_drawn(self):
        out = self.out("grid")
        r = self.sweep(out, "--best", "swing_residual_rms_deg", "--best-count", "4")
        with open(os.path.join(out, "runs.csv"), newline="") as fh:
            rows = list(csv.DictReader(fh))
        ranked = sorted((r2 for r2 in rows if r2["status"] == "completed"),
                        key=lambda x: float(x["swing_residual_rms_deg"]))[:4]
        with open(os.path.join(out, "best.json")) as fh:
            best = json.load(fh)
        self.assertEqual(best["metric"], "swing_residual_rms_deg")
        self.assertFalse(best["maximize"])
        self.assertEqual(best["runs"], [int(x["index"]) for x in ranked])
        with open(os.path.join(out, "best.csv"), newline="") as fh:
            saved = list(csv.DictReader(fh))
        self.assertEqual(saved, ranked)  # runs.csv's rows, best first
        self.assertIn("best 4 by swing_residual_rms_deg", r.stdout)
        printed = [int(line.split()[1]) for line in r.stdout.splitlines() if re.match(r"^\s+\d+\s+\d+\s", line)]
        self.assertEqual(printed, best["runs"])
        # the greatest instead
        out2 = self.out("max")
        self.sweep(out2, "--best", "tracking_error_mean_m:max", "--best-count", "2")
        with open(os.path.join(out2, "best.json")) as fh:
            worst = json.load(fh)
        with open(os.path.join(out2, "runs.csv"), newline="") as fh:
            rows2 = list(csv.DictReader(fh))
        self.assertTrue(worst["maximize"])
        self.assertEqual(worst["runs"], [int(x["index"]) for x in
                                         sorted((x for x in rows2 if x["status"] == "completed"),
                                                key=lambda x: -float(x["tracking_error_mean_m"]))[:2]])
        # heat maps for the two grid parameters
        p = piped([SLUNG, "plot", out])
        self.assertEqual(p.returncode, 0, p.stderr)
        figs = os.listdir(os.path.join(out, "figures"))
        for metric in ("swing_residual_rms_deg", "oscillation_rms_deg", "tracking_error_mean_m"):
            self.assertIn(f"sweep_heat_map_{metric}.png", figs)
            self.assertGreater(os.path.getsize(os.path.join(out, "figures", f"sweep_heat_map_{metric}.png")), 10000)

    def test_one_grid_parameter_has_no_heat_map_and_a_bad_metric_is_refused_before_any_run(self):
        out = self.out("one")
        r = piped([SLUNG, "sweep", os.path.join(SC, "step.yaml"), "--runs", "1", "--set", "simulation.duration=5",
                   "--grid", "damping.feedback_gain=[0.2,0.3]", "--out", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        p = piped([SLUNG, "plot", out])
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertFalse(any(f.startswith("sweep_heat_map") for f in os.listdir(os.path.join(out, "figures"))))
        r = piped([SLUNG, "sweep", os.path.join(SC, "step.yaml"), "--runs", "1", "--best", "swing_bogus",
                   "--out", self.out("bad")])
        self.assertEqual(r.returncode, 2)
        self.assertIn("--best swing_bogus: not a campaign metric (", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.out("bad"), "sweep.json")))


if __name__ == "__main__":
    unittest.main()
