#!/usr/bin/python3
"""Hostile input, class by class (issue 15): every case must end in one of three outcomes -
a clear error (exit 2, one line naming what is wrong, nothing written), a run that says it
failed (exit 5, status and reason, no metrics that read as a result), or a completed run with
finite outputs. Needs SLUNG_CLI."""
import json
import math
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mavpeer  # noqa: E402
from netutil import free_port  # noqa: E402

CLI = os.environ.get("SLUNG_CLI", "slung")
SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STEP = os.path.join(SRC, "scenarios", "step.yaml")


def slung(*args, timeout=120, **kw):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=timeout, **kw)


class Case(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_trust_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def out(self, name):
        return os.path.join(self.tmp, name)

    def assert_clear_error(self, r, *words, out=None):
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        lines = r.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, r.stderr)
        self.assertLess(len(lines[0]), 600, "an error line quotes at most a short prefix")
        for w in words:
            self.assertIn(w, lines[0])
        if out is not None:
            self.assertFalse(os.path.exists(out) and os.listdir(out), f"{out} was written")

    def assert_failed_run(self, r, out, reason_words=()):
        self.assertEqual(r.returncode, 5, r.stdout + r.stderr)
        with open(os.path.join(out, "summary.json")) as fh:
            s = json.load(fh)
        self.assertIn(s["status"], ("diverged", "faulted"))
        for w in reason_words:
            self.assertIn(w, s["status_reason"])
        for key in ("tracking_error_mean_m", "swing_peak_deg", "wind_estimate_error_N"):
            self.assertIsNone(s[key], key)  # nothing that reads like a result
        return s


class Status(Case):
    """Runs that fail say so: status, reason, exit 5, no numbers that look like success."""

    def test_huge_gains_diverge(self):
        out = self.out("k2")
        r = slung("run", STEP, "--no-log", "--out", out, "--set", "controller.K2=[1e6,1e6,1e6,1e6,1e6]")
        self.assert_failed_run(r, out, ["non-finite"])
        self.assertIn("diverged", r.stdout)
        self.assertNotIn("nan", r.stdout.lower())

    def test_absurd_mass_is_not_a_perfect_run(self):
        out = self.out("mass")
        r = slung("run", STEP, "--no-log", "--out", out, "--set", "vehicle.mass=1e308")
        self.assert_failed_run(r, out)

    def test_a_runaway_wind_estimate_is_divergence(self):
        # 30 N of wind through the attitude loop: the vehicle cannot hold it at the tilt limit
        out = self.out("wind")
        r = slung("run", STEP, "--no-log", "--out", out, "--set", "wind.mean=[30,0,0]",
                  "--set", "plant.type=attitude_loop")
        s = self.assert_failed_run(r, out, ["wind estimate"])
        self.assertLess(s["status_time_s"], 60.0)

    def test_compare_says_which_mode_failed(self):
        out = self.out("cmp")
        r = slung("compare", STEP, "--modes", "none,zv", "--no-log", "--out", out,
                  "--set", "controller.K2=[1e6,1e6,1e6,1e6,1e6]")
        self.assertEqual(r.returncode, 5, r.stdout + r.stderr)
        with open(os.path.join(out, "compare.json")) as fh:
            self.assertEqual({m["status"] for m in json.load(fh)["runs"]}, {"diverged"})

    def test_a_good_run_is_completed_and_finite(self):
        out = self.out("ok")
        r = slung("run", STEP, "--no-log", "--out", out, "--set", "simulation.duration=10")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "summary.json")) as fh:
            s = json.load(fh)
        self.assertEqual(s["status"], "completed")
        self.assertTrue(all(math.isfinite(s[k]) for k in ("tracking_error_mean_m", "swing_peak_deg")))


class SmallDisk:
    """A tmpfs of a given size (root only), for a disk that fills up."""

    def __init__(self, path, size):
        self.path, self.size = path, size

    def __enter__(self):
        os.makedirs(self.path, exist_ok=True)
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={self.size}", "tmpfs", self.path],
                           capture_output=True, text=True)
        if r.returncode != 0:
            raise unittest.SkipTest(f"cannot mount a tmpfs here: {r.stderr.strip()}")
        return self

    def grow(self, size):
        subprocess.run(["mount", "-o", f"remount,size={size}", self.path], check=True)

    def __exit__(self, *exc):
        subprocess.run(["umount", self.path], check=True)


def complete_csv(path):
    with open(path) as fh:
        text = fh.read()
    return text.endswith("\n") and len({len(line.split(",")) for line in text.splitlines()}) == 1


class Outputs(Case):
    """Outputs are complete or absent; a failed write is an error (exit 1) naming the file
    and the reason; a sweep never loses a finished row; a reused --out keeps nothing stale."""

    def assert_write_error(self, r):
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("No space left on device", r.stderr)
        # one line for the error (a warning of the log's size may come before it)
        errors = [x for x in r.stderr.strip().splitlines() if not x.startswith("slung: warning: ")]
        self.assertEqual(len(errors), 1, r.stderr)

    def assert_no_partial(self, folder):
        for root, _, files in os.walk(folder):
            for f in files:
                self.assertNotIn(".tmp-", f, "a temporary was left behind")

    def test_a_sweep_on_a_full_disk_fails_and_resumes_without_losing_a_row(self):
        with SmallDisk(self.out("disk"), "64k") as disk:
            out = os.path.join(disk.path, "sw")
            args = ["sweep", STEP, "--runs", "600", "--seed", "3", "--set", "simulation.duration=1",
                    "--vary", "load.length=uniform(3.4,5.0)", "--out", out]
            r = slung(*args)
            self.assert_write_error(r)
            self.assertFalse(os.path.exists(os.path.join(out, "runs.csv")))
            self.assertFalse(os.path.exists(os.path.join(out, "aggregate.json")))
            parts = os.path.join(out, "parts")
            done = sum(1 for f in os.listdir(parts) for line in open(os.path.join(parts, f))
                       if line.endswith("\n"))
            self.assertGreater(done, 10)
            disk.grow("8m")
            r = slung(*args, "--resume")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            ran = int(r.stdout.split()[0])
            self.assertLessEqual(ran, 600 - done + 1)  # the rows on the disk were not run again
            with open(os.path.join(out, "runs.csv")) as fh:
                idx = [int(line.split(",")[0]) for line in fh.readlines()[1:]]
            self.assertEqual(sorted(idx), list(range(600)))
            self.assert_no_partial(out)

    def test_a_log_that_cannot_fit_is_refused_before_anything_is_written(self):
        with SmallDisk(self.out("disk"), "200k") as disk:
            for fmt in ("csv", "mat", "mcap"):
                out = os.path.join(disk.path, fmt)
                r = slung("run", STEP, "--out", out, "--format", fmt)
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertRegex(r.stderr, r"the log would take about [\d.]+ MB \(3001 rows.*, more than the 0 MB free")
                self.assertFalse(os.path.exists(out))

    def test_a_log_that_does_not_fit_is_absent_not_cut(self):
        # each log fits the disk alone (the check before the runs passes), two do not: the
        # second run's write fails (sizes: step 2.6 / 1.5 / 13.4 MB, step_damped 2.8 / 1.5 /
        # 13.8 MB as csv / mat / mcap)
        damped = os.path.join(os.path.dirname(STEP), "step_damped.yaml")
        for fmt, name, size in (("csv", "log.csv", "4m"), ("mat", "log.mat", "2500k"), ("mcap", "log.mcap", "20m")):
            with SmallDisk(self.out("disk"), size) as disk:
                out = os.path.join(disk.path, fmt)
                r = slung("run", STEP, damped, "--out", out, "--format", fmt)
                self.assert_write_error(r)
                self.assertIn(name, r.stderr)
                self.assertTrue(os.path.exists(os.path.join(out, "step", "summary.json")))
                self.assertFalse(os.path.exists(os.path.join(out, "step_damped", name)))
                self.assertFalse(os.path.exists(os.path.join(out, "step_damped", "summary.json")))
                self.assert_no_partial(out)

    def test_compare_on_a_full_disk_fails(self):
        # one run's log fits (the check before the runs passes), four do not
        with SmallDisk(self.out("disk"), "5m") as disk:
            out = os.path.join(disk.path, "cmp")
            r = slung("compare", STEP, "--modes", "none,zv,zvd,ei", "--out", out)
            # warned of before the runs: four logs take more than half of the disk
            self.assertRegex(r.stderr.split("\n")[0],
                             r"^slung: warning: step: the logs of 4 runs will take about [\d.]+ MB \(3001 rows each")
            self.assert_write_error(r)
            self.assertFalse(os.path.exists(os.path.join(out, "compare.json")))
            self.assert_no_partial(out)

    def test_plot_on_a_full_disk_fails(self):
        src = self.out("src")
        self.assertEqual(slung("run", STEP, "--out", src, "--set", "simulation.duration=20").returncode, 0)
        with SmallDisk(self.out("disk"), "1m") as disk:  # figdata.json fits, the figures do not
            out = os.path.join(disk.path, "fig")
            r = slung("plot", src, "--out", out, env={**os.environ, "MPLBACKEND": "Agg"})
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn("No space left on device", r.stderr)
            self.assertIn(".png", r.stderr)  # names the file
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertFalse(os.path.exists(os.path.join(out, "index.html")))
            self.assert_no_partial(out)

    def test_a_reused_out_keeps_nothing_stale(self):
        out = self.out("reuse")
        self.assertEqual(slung("run", STEP, "--out", out, "--set", "simulation.duration=2").returncode, 0)
        self.assertTrue(os.path.exists(os.path.join(out, "log.csv")))
        self.assertEqual(slung("run", STEP, "--out", out, "--no-log", "--set", "simulation.duration=2").returncode, 0)
        self.assertFalse(os.path.exists(os.path.join(out, "log.csv")))
        r = slung("plot", out)
        self.assertEqual(r.returncode, 2)  # no log to plot: not the old one with the new summary
        self.assertIn("no log.csv", r.stderr)


class Inputs(Case):
    """Input that YAML or the shell accept but slung must not: refused with exit 2, one line
    naming what is wrong, nothing written."""

    def scenario(self, text, name="s.yaml", mode="w"):
        path = self.out(name)
        with open(path, mode) as fh:
            fh.write(text)
        return path

    def run_refused(self, *args, words=()):
        out = self.out("never")
        r = slung(*args, "--out", out)
        self.assert_clear_error(r, *words, out=out)

    def test_yaml_a_scenario_must_not_hold(self):
        cases = [
            ("damping: {mode: zv}\nsimulation: {duration: 1}\ndamping: {switch_time: 2.0}\n", "given twice"),
            ("load: {length: 3.8, length: 4.0}\n", "given twice"),
            ("load: {length: 4.2}\n---\nload: {length: 3.0}\n", "YAML documents"),
            ("load: {length: !!float 4.2}\n", "tag"),
            ("load.length: 3.8\n", "a key with a '.'"),
            ("name: " + "x" * 1000000 + "\nbogus: 1\n", "unknown key"),
            ("load: {length: [" + "1," * 200000 + "1]}\n", "load.length"),
        ]
        for text, word in cases:
            with self.subTest(word=word):
                self.run_refused("run", self.scenario(text), words=[word])
        with self.subTest(word="utf-8"):
            self.run_refused("run", self.scenario(b"name: \xff\xfe\n", mode="wb"), words=["not UTF-8"])

    def test_set_errors_name_the_set_argument(self):
        self.run_refused("run", STEP, "--set", "load.length=-1", words=["--set load.length=-1", "load.length"])
        self.run_refused("run", STEP, "--set", "load.length=" + "9" * 100000, words=["--set"])
        self.run_refused("run", STEP, "--set", "damping.mode=zv+zvd", words=["--set damping.mode=zv+zvd"])

    def test_files_that_are_not_regular_or_too_big(self):
        fifo = self.out("fifo.csv")
        os.mkfifo(fifo)
        for path, word in ((fifo, "not a regular file"), ("/dev/zero", "not a regular file")):
            with self.subTest(path=path):
                s = self.scenario(f"controller: {{type: open_loop, open_loop_file: {path}}}\n")
                self.run_refused("run", s, words=[word])
        self.run_refused("run", "/dev/zero", words=["not a regular file"])
        big = self.scenario("name: big\n" + "# padding\n" * 500000)
        self.run_refused("run", big, words=["larger than"])
        pts = ",".join("[0,0,-10]" for _ in range(100001))
        self.run_refused("run", self.scenario(f"mission: {{type: waypoints, waypoints: [{pts}]}}\n"),
                         words=["waypoints"])

    def test_options_are_checked_like_fields(self):
        sweep = ["sweep", STEP, "--set", "simulation.duration=1"]
        for extra, word in ((["--runs", "-1"], "--runs"), (["--runs", "1000000000"], "--runs"),
                            (["--threads", "100000"], "--threads"), (["--seed", "-1"], "--seed"),
                            (["--runs", "3", "--only", "99"], "--only 99"),
                            (["--shard", "1/2/3"], "--shard 1/2/3")):
            with self.subTest(option=extra):
                self.run_refused(*sweep, *extra, words=[word])
        fly = ["fly", STEP, "--connect", "udp:127.0.0.1:9"]
        for extra in (["--speedup", "0"], ["--speedup", "-1"], ["--link-timeout", "-1"],
                      ["--link-timeout", "nan"], ["--swing-limit-deg", "nan"], ["--duration", "nan"],
                      ["--mode-number", "-1"]):
            with self.subTest(option=extra):
                self.run_refused(*fly, *extra, words=[extra[0]])


def state_with(bad_after, bad):
    """A hovering vehicle whose samples become `bad(t)` (a dict of fields) after bad_after [s]."""
    def step(peer, t):
        kw = bad(t) if t >= bad_after else {}
        peer.state(t, **kw)
    return step


class HostilePeer(Case):
    """`slung fly` against a scripted autopilot on 127.0.0.1 that lies, changes its mind or
    falls silent: a bad sample is dropped and counted, persistent bad data or a lost vehicle
    is a safety stop (exit 4) with its reason, and fly.json is written in every case."""

    def fly(self, script, *extra, duration="3", signal_at=None):
        port = free_port()
        peer = mavpeer.Peer(port, **getattr(script, "ids", {}))

        def run():
            peer.wait_for_fly()
            script(peer)

        th = threading.Thread(target=run, daemon=True)
        th.start()
        out = self.out("fly")
        p = subprocess.Popen([CLI, "fly", STEP, "--connect", f"udp:127.0.0.1:{port}", "--out", out,
                              "--duration", duration, *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        if signal_at is not None:
            time.sleep(signal_at)
            p.send_signal(signal.SIGHUP)
        stdout, stderr = p.communicate(timeout=60)
        th.join(timeout=30)
        peer.close()
        with open(os.path.join(out, "fly.json")) as fh:
            report = json.load(fh)
        return p.returncode, report, out, peer, stdout + stderr

    def assert_finite_log(self, out):
        with open(os.path.join(out, "log.csv")) as fh:
            rows = fh.read().splitlines()[1:]
        self.assertGreater(len(rows), 10)
        for row in rows:
            self.assertTrue(all(math.isfinite(float(x)) for x in row.split(",")), row[:80])

    def test_a_few_nan_samples_are_dropped_and_the_flight_goes_on(self):
        nan = float("nan")

        def script(peer):
            k = [0]

            def step(p, t):
                k[0] += 1
                if k[0] % 7 == 0:
                    p.state(t, p=(nan, 0.0, -10.0))
                elif k[0] in (60, 61):
                    p.state(t, angles=(nan, nan))  # two NaN encoder samples
                else:
                    p.state(t)
            peer.play(4.0, step)
        rc, rep, out, _, text = self.fly(script)
        self.assertEqual(rc, 0, text)
        self.assertEqual(rep["stop_reason"], "completed")
        self.assertGreater(rep["rejected_samples"]["state"], 10)
        self.assertGreaterEqual(rep["rejected_samples"]["load_angles"], 2)
        self.assert_finite_log(out)

    def test_persistent_bad_data_is_a_safety_stop(self):
        for name, bad in (("nan", lambda t: {"p": (float("nan"),) * 3}),
                          ("absurd speed", lambda t: {"v": (3e38, 0.0, 0.0)}),
                          ("a jump", lambda t: {"p": (500.0, 0.0, -10.0)}),
                          ("load beyond 90 deg", lambda t: {"angles": (0.0, 2.0)})):
            with self.subTest(name):
                rc, rep, out, _, text = self.fly(lambda peer: peer.play(4.0, state_with(1.0, bad)))
                self.assertEqual(rc, 4, text)
                self.assertTrue(rep["stop_reason"].startswith("bad data"), rep["stop_reason"])
                self.assertGreater(rep["stopped_at_s"], 0.9)
                self.assertLess(rep["stopped_at_s"], 1.0 + 0.5 + 0.2)  # within the link timeout
                self.assert_finite_log(out)

    def test_another_system_is_ignored_and_set_points_go_to_the_vehicle(self):
        def script(peer):
            intruder = mavpeer.Peer(0, sysid=42, compid=154, bind=False)
            intruder.addr = peer.addr
            intruder.sock.close()
            intruder.sock = peer.sock  # same port, other ids

            def step(p, t):
                p.state(t)
                intruder.state(t, p=(float("nan"), 0.0, 0.0), v=(3e38, 0, 0))
                intruder.heartbeat(5)
            peer.play(4.0, step)
        script.ids = {"sysid": 7, "compid": 3}
        rc, rep, out, peer, text = self.fly(script)
        self.assertEqual(rc, 0, text)
        self.assertEqual(rep["vehicle"], {"sysid": 7, "compid": 3})
        self.assertGreater(rep["ignored_frames_from_others"], 50)
        self.assertEqual(rep["rejected_samples"]["state"], 0)  # never even looked at
        targets = {(p[36], p[37]) for m, _, _, p in peer.received if m == 82 and len(p) >= 38}
        self.assertEqual(targets, {(7, 3)})
        self.assert_finite_log(out)

    def test_a_mode_change_or_a_lost_heartbeat_stops_commanding(self):
        def mode_change(peer):
            peer.play(1.0, mavpeer.hover, custom_mode=4)
            peer.play(2.0, mavpeer.hover, custom_mode=5)  # the pilot takes over (LOITER)

        rc, rep, _, _, text = self.fly(mode_change)
        self.assertEqual(rc, 4, text)
        self.assertTrue(rep["stop_reason"].startswith("mode change"), rep)
        self.assertLess(rep["stopped_at_s"], 1.5)

        def silent_heartbeat(peer):
            peer.play(1.0, mavpeer.hover)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 3.0:  # state, but no heartbeat
                mavpeer.hover(peer, time.monotonic() - t0)
                time.sleep(0.02)

        rc, rep, _, _, text = self.fly(silent_heartbeat, "--set", "flight.heartbeat_timeout=1.0")
        self.assertEqual(rc, 4, text)
        self.assertEqual(rep["stop_reason"], "heartbeat lost")
        self.assertLess(rep["stopped_at_s"], 2.5)

    def test_a_hangup_ends_the_flight_with_its_report(self):
        rc, rep, out, _, text = self.fly(lambda peer: peer.play(4.0, mavpeer.hover), signal_at=1.5)
        self.assertEqual(rc, 4, text)
        self.assertEqual(rep["stop_reason"], "interrupted")
        self.assertTrue(os.path.isfile(os.path.join(out, "summary.json")))
        self.assert_finite_log(out)

    def test_a_refusal_says_how_long_it_waited_and_writes_its_report(self):
        rc, rep, _, _, text = self.fly(lambda peer: peer.play(2.0, mavpeer.hover, custom_mode=5),
                                       "--start-timeout", "1")
        self.assertEqual(rc, 3, text)
        self.assertIn("custom mode 5", rep["stop_reason"])
        self.assertGreaterEqual(rep["stopped_at_s"], 1.0)
        self.assertNotIn("after 0.00 s", text)


class HostileClient(Case):
    """`slung sitl` against clients that send what it must not apply."""

    def test_sitl_applies_only_good_set_points_from_its_one_client(self):
        port = free_port()
        sitl = subprocess.Popen([CLI, "sitl", STEP, "--listen", f"udp:127.0.0.1:{port}", "--duration", "4"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            self.assertIn("sitl:", sitl.stdout.readline())
            client = mavpeer.Peer(port, sysid=255, compid=190, bind=False)
            other = mavpeer.Peer(port, sysid=255, compid=190, bind=False)
            client.heartbeat(0)
            nan = float("nan")
            tilt = (0.9659, 0.2588, 0.0, 0.0)  # 30 deg roll
            t0 = time.monotonic()
            while time.monotonic() - t0 < 2.0:
                client.setpoint(q=(nan, 0.0, 0.0, 0.0), thrust=nan)     # not finite
                client.setpoint(q=tilt, thrust=0.9, type_mask=0x00)       # asks for body rates
                client.setpoint(q=tilt, thrust=0.9, target=(42, 1))       # for another vehicle
                other.setpoint(q=tilt, thrust=0.9)                        # another client
                time.sleep(0.02)
            pos = client.positions()
            self.assertGreater(len(pos), 20)
            self.assertTrue(all(math.isfinite(x) for p in pos for x in p))
            last = pos[-1]
            self.assertLess(math.dist(last[:3], (0.0, 0.0, -10.0)), 0.5)  # none of them applied
            # a good set-point from the client moves it
            t0 = time.monotonic()
            while time.monotonic() - t0 < 1.5:
                client.setpoint(q=tilt, thrust=0.55)
                time.sleep(0.02)
            self.assertGreater(abs(client.positions()[-1][1]), 0.3)  # rolled right: drifts east
        finally:
            sitl.kill()
            _, err = sitl.communicate()


class Paths(Case):
    """Nothing outside what was asked: outputs stay under --out, plotting runs no shell."""

    def test_scenario_names_stay_under_out(self):
        a, b = self.out("a.yaml"), self.out("b.yaml")
        with open(a, "w") as fh:
            fh.write("name: ../escaped\nsimulation: {duration: 1}\n")
        with open(b, "w") as fh:
            fh.write(f"name: {self.tmp}/absolute\nsimulation: {{duration: 1}}\n")
        out = self.out("out")
        r = slung("run", a, b, "--no-log", "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "escaped")))
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "absolute")))
        self.assertEqual(len(os.listdir(out)), 2)

    def test_plot_runs_no_shell(self):
        evil = self.out("x';touch INJECTED;'")
        r = slung("run", STEP, "--out", evil, "--set", "simulation.duration=2")
        self.assertEqual(r.returncode, 0, r.stderr)
        r = slung("plot", evil, cwd=self.tmp, env={**os.environ, "MPLBACKEND": "Agg"})
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "INJECTED")))
        self.assertTrue(os.path.isfile(os.path.join(evil, "figures", "fig06_tracking_error.png")))


if __name__ == "__main__":
    unittest.main()
