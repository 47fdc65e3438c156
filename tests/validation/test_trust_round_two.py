#!/usr/bin/python3
"""Hostile input, round two (issue 24): each case below failed on the code before the issue
and must pass after. The flight cases play a scripted autopilot on 127.0.0.1 (mavpeer);
the Python cases need PYTHONPATH with the built package. Needs SLUNG_CLI."""
import html.parser
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mavpeer  # noqa: E402
import test_trust  # noqa: E402  (its Case: a temporary folder, clear errors)
from netutil import free_port, free_tcp_port  # noqa: E402

CLI = os.environ.get("SLUNG_CLI", "slung")
SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STEP = os.path.join(SRC, "scenarios", "step.yaml")
FLIGHT = os.path.join(SRC, "scenarios", "step_flight.yaml")
BOMB = "".join(f"{c}: &{c} [" + ",".join([f"*{p}"] * 9 if p else ['"lol"'] * 9) + "]\n"
               for p, c in zip([None] + list("abcdefgh"), "abcdefghi"))  # 9^9 nodes in 600 bytes


def slung(*args, timeout=120, **kw):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=timeout, **kw)


class Case(test_trust.Case):
    def assert_clear_error(self, r, *words, out=None):
        # round one's clear error, and no control character in its line (issue 24)
        super().assert_clear_error(r, *words, out=out)
        line = r.stderr.strip()
        self.assertFalse(any(ord(c) < 0x20 for c in line), repr(line))


class StaleState(Case):
    """1. fly never commands on a state older than its link timeout, whatever the settings."""

    def test_a_link_timeout_beyond_its_bound_is_refused_as_a_field_and_as_an_option(self):
        out = self.out("never")
        r = slung("fly", STEP, "--connect", "udp:127.0.0.1:9", "--out", out, "--set", "flight.link_timeout=1e9")
        self.assert_clear_error(r, "flight.link_timeout", "(0, 2]", out=out)
        r = slung("fly", STEP, "--connect", "udp:127.0.0.1:9", "--out", out, "--link-timeout", "60")
        self.assert_clear_error(r, "--link-timeout", "(0, 2]", out=out)
        for field, value in (("flight.heartbeat_timeout", "1e9"), ("flight.swing_limit_deg", "89"),
                             ("controller.attitude.max_tilt_deg", "89"), ("flight.max_late_periods", "0")):
            r = slung("run", STEP, "--no-log", "--out", out, "--set", f"{field}={value}")
            self.assert_clear_error(r, field, out=out)

    def test_at_the_longest_link_timeout_a_silent_vehicle_stops_the_flight(self):
        # the state stops 1 s into the flight; at the bound (2 s) fly stops by 3 s + a step,
        # sends nothing after and no hold at the old position (before: 76 more set-points,
        # completed, exit 0, a hold 3 s old)
        port = free_port()
        peer = mavpeer.Peer(port)

        def script():
            peer.wait_for_fly()
            peer.play(1.5, mavpeer.hover)
            peer.play(4.0, mavpeer.hover, with_state=False)

        th = threading.Thread(target=script, daemon=True)
        th.start()
        out = self.out("fly")
        r = slung("fly", STEP, "--connect", f"udp:127.0.0.1:{port}", "--out", out, "--duration", "5",
                  "--set", "flight.link_timeout=2")
        th.join(timeout=30)
        peer.close()
        self.assertEqual(r.returncode, 4, r.stdout + r.stderr)
        with open(os.path.join(out, "fly.json")) as fh:
            rep = json.load(fh)
        self.assertEqual(rep["stop_reason"], "link lost (no state)")
        self.assertLess(rep["stopped_at_s"] - rep["last_state_at_s"], 2.0 + 0.1)
        self.assertEqual(rep["on_stop"]["sent"], "nothing")
        self.assertEqual([m for m, *_ in peer.received if m == 84], [])


class Flood(Case):
    """3. A peer that floods the link cannot starve the control loop: fly still makes its
    stop, exits, writes fly.json and obeys SIGTERM."""

    def fly_flooded(self, rate_bps=None, sigterm_after=None, flood_s=8.0):
        port = free_tcp_port()
        peer = mavpeer.TcpPeer(port)
        out = self.out("flood%d" % port)
        p = subprocess.Popen([CLI, "fly", STEP, "--connect", f"tcp:127.0.0.1:{port}", "--out", out, "--duration",
                              "20"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        peer.wait_for_fly()
        flood_started = []

        def script():
            t0 = time.monotonic()
            k = 0
            while time.monotonic() - t0 < 1.5:  # a good vehicle first: fly starts
                if k % 5 == 0:
                    peer.heartbeat(4)
                peer.state(time.monotonic() - t0)
                k += 1
                time.sleep(0.02)
            chunk = b"\xfd\xff\x00" * 21845  # 64 KiB of false frame starts
            flood_started.append(time.monotonic())
            peer.sock.setblocking(True)
            peer.sock.settimeout(1.0)
            while time.monotonic() - flood_started[0] < flood_s:
                try:
                    if rate_bps is None:
                        peer.sock.sendall(chunk)
                    else:
                        peer.sock.sendall(chunk)
                        time.sleep(len(chunk) / rate_bps)
                except (socket.timeout, BrokenPipeError, ConnectionResetError, OSError):
                    if p.poll() is not None:
                        return

        th = threading.Thread(target=script, daemon=True)
        th.start()
        if sigterm_after is not None:
            while not flood_started:
                time.sleep(0.01)
            time.sleep(sigterm_after)
            t_sig = time.monotonic()
            p.send_signal(signal.SIGTERM)
        try:
            text, _ = p.communicate(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
        t_end = time.monotonic()
        th.join(timeout=15)
        peer.close()
        with open(os.path.join(out, "fly.json")) as fh:
            rep = json.load(fh)
        return p.returncode, rep, text, t_end - (t_sig if sigterm_after is not None else flood_started[0])

    def test_a_flood_of_false_frame_starts_ends_in_a_stop(self):
        # before: set-points stopped 0.5 s into the flood and fly never exited
        rc, rep, text, after = self.fly_flooded()
        self.assertEqual(rc, 4, text)
        self.assertTrue(rep["stop_reason"].startswith("link lost"), rep["stop_reason"])
        self.assertLess(after, 0.5 + 2.0, text)  # the link timeout, and slack for the exit
        self.assertGreater(rep["read_budget_hits"], 0)

    def test_sigterm_stops_a_flooded_flight(self):
        rc, rep, text, after = self.fly_flooded(sigterm_after=0.2)
        self.assertIn(rc, (4,), text)
        self.assertIn(rep["stop_reason"], ("interrupted", "link lost (no state)", "link lost (no load angles)"))
        self.assertLess(after, 1.5, text)

    def test_at_5_mb_per_s_the_loop_keeps_its_schedule(self):
        # before: 22 ms mean jitter, 150 ms worst at 5 MB/s. The reads are bounded (32 KiB,
        # a quarter period a step), so the schedule holds while the flood makes the state
        # stale, and the link timeout ends the flight
        rc, rep, text, _ = self.fly_flooded(rate_bps=5e6)
        self.assertEqual(rc, 4, text)
        self.assertLess(rep["loop_jitter_us"]["mean"], 5000, rep["loop_jitter_us"])
        self.assertLess(rep["loop_jitter_us"]["max"], 50000, rep["loop_jitter_us"])


class Watchdog(Case):
    """3. The deadline watchdog: a loop held up for 0.3 s (SIGSTOP, as a starved machine
    would) stops at its next step, hands the vehicle over and writes fly.json."""

    def test_a_loop_held_up_stops_and_hands_over(self):
        port = free_port()
        peer = mavpeer.Peer(port)
        th = threading.Thread(target=lambda: (peer.wait_for_fly(), peer.play(5.0, mavpeer.hover)), daemon=True)
        th.start()
        out = self.out("wd")
        p = subprocess.Popen([CLI, "fly", STEP, "--connect", f"udp:127.0.0.1:{port}", "--out", out, "--duration", "8"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        time.sleep(2.0)
        p.send_signal(signal.SIGSTOP)
        time.sleep(0.3)  # 15 control periods at 50 Hz; the watchdog allows 5
        p.send_signal(signal.SIGCONT)
        text, _ = p.communicate(timeout=30)
        th.join(timeout=15)
        peer.close()
        self.assertEqual(p.returncode, 4, text)
        with open(os.path.join(out, "fly.json")) as fh:
            rep = json.load(fh)
        self.assertTrue(rep["stop_reason"].startswith("loop overrun"), rep["stop_reason"])
        self.assertGreater(rep["late_by_s"], 0.1)
        self.assertEqual(rep["on_stop"]["sent"], "position hold (SET_POSITION_TARGET_LOCAL_NED)")


class SitlFlood(Case):
    """3. slung sitl keeps its vehicle's clock while its client floods it."""

    def test_sitl_keeps_its_schedule_under_a_flood(self):
        port = free_port()
        sitl = subprocess.Popen([CLI, "sitl", STEP, "--listen", f"udp:127.0.0.1:{port}", "--duration", "3"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            self.assertIn("sitl:", sitl.stdout.readline())
            client = mavpeer.Peer(port, sysid=255, compid=190, bind=False)
            client.heartbeat(0)
            junk = b"\xfd\xff\x00" * 21000
            t0 = time.monotonic()
            while time.monotonic() - t0 < 2.0:
                for _ in range(20):
                    try:
                        client.sock.sendto(junk, client.addr)
                    except OSError:
                        pass
                client.drain()
            n = len(client.positions())
            self.assertGreater(n, 0.8 * 2.0 * 50, n)  # its 50 Hz state kept coming
            sitl.communicate(timeout=30)  # and it ends at its duration
        finally:
            if sitl.poll() is None:
                sitl.kill()
                sitl.communicate()
            client.close()


class Physics(Case):
    """4. physics serves one client and checks --out before it serves."""

    def start(self, *extra):
        port = free_port()
        p = subprocess.Popen([CLI, "physics", STEP, "--listen", f"udp:127.0.0.1:{port}", "--idle-timeout", "2",
                              *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        return port, p

    @staticmethod
    def packet(frame, pwm=1000):
        return struct.pack("<HHI16H", 18458, 1000, frame, *([pwm] * 4 + [0] * 12))

    def test_a_second_client_cannot_reset_the_vehicle(self):
        port, p = self.start("--out", self.out("phys"))
        try:
            self.assertIn("physics:", p.stdout.readline())
            a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            a.settimeout(2.0)
            b.settimeout(0.5)
            for frame in range(1, 501):
                a.sendto(self.packet(frame), ("127.0.0.1", port))
                t_a = json.loads(a.recvfrom(4096)[0].decode())["timestamp"]
            b.sendto(self.packet(0), ("127.0.0.1", port))  # another program, frame 0
            with self.assertRaises(socket.timeout):
                b.recvfrom(4096)  # not answered
            a.sendto(self.packet(501), ("127.0.0.1", port))
            t_next = json.loads(a.recvfrom(4096)[0].decode())["timestamp"]
            self.assertAlmostEqual(t_next, t_a + 0.001, places=6)  # before: t went back to 0.0017
            a.close()
            b.close()
            stdout, _ = p.communicate(timeout=30)
            self.assertIn("1 servo packets from other senders ignored", stdout)
            self.assertTrue(os.path.isfile(os.path.join(self.out("phys"), "physics.csv")))
            # issue 33: the scenario as served, for `slung fly DIR/scenario.yaml`
            served = os.path.join(self.out("phys"), "scenario.yaml")
            r = slung("run", served, "--no-log", "--out", self.out("again"), "--set", "simulation.duration=1")
            self.assertEqual(r.returncode, 0, r.stderr)
        finally:
            if p.poll() is None:
                p.kill()

    def test_an_unwritable_out_is_refused_before_serving(self):
        blocker = self.out("file")
        with open(blocker, "w") as fh:
            fh.write("x")
        t0 = time.monotonic()
        port, p = self.start("--out", blocker)
        stdout, stderr = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 2, stdout + stderr)
        self.assertNotIn("physics:", stdout)  # never listened
        self.assertIn("output directory", stderr)
        self.assertLess(time.monotonic() - t0, 2.0)


class Python(Case):
    """5. The Python API: re-entrancy refused, Ctrl-C seen during runs."""

    def python(self, code, **kw):
        return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, **kw)

    def test_a_controller_that_steps_its_own_simulator_is_an_error_not_a_deadlock(self):
        code = f"""
import slung
class Nosy:
    def step(self, input, dt):
        sim.state()
        return [0.0, 0.0, -27.0]
sim = slung.Simulator({STEP!r}, controller=Nosy())
try:
    sim.step()
    print("no error")
except RuntimeError as e:
    print("RuntimeError:", e)
"""
        p = self.python(code)
        try:
            out, err = p.communicate(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
        self.assertEqual(p.returncode, 0, err)
        self.assertIn("RuntimeError: this Simulator is busy in this thread", out)

    def interrupt(self, call):
        code = f"""
import sys, time, slung
print("start", flush=True)
try:
    {call}
    print("finished", flush=True)
except KeyboardInterrupt:
    print("interrupted", time.monotonic(), flush=True)
"""
        p = self.python(code)
        try:
            self.assertEqual(p.stdout.readline().strip(), "start")
            time.sleep(1.0)
            t_sig = time.monotonic()
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=60)
        finally:
            if p.poll() is None:
                p.kill()
        self.assertIn("interrupted", out, err)
        t_seen = float(out.split("interrupted")[1].split()[0])
        return t_seen - t_sig

    def test_ctrl_c_stops_a_run_within_a_tenth_of_a_second(self):
        # 100,000 simulated seconds: about 30 s of run (before: seen only when the run ended)
        delay = self.interrupt(f"slung.run(slung.Scenario.load({STEP!r}, ['simulation.duration=100000']), log=False)")
        self.assertLess(delay, 0.1 + 0.1)  # the poll's 50 ms, and the interpreter's own start

    def test_ctrl_c_stops_a_sweep_and_a_stepped_run(self):
        delay = self.interrupt(f"slung.sweep({STEP!r}, runs=400, threads=2, sets=['simulation.duration=60'])")
        self.assertLess(delay, 0.2)
        delay = self.interrupt(f"slung.Simulator(slung.Scenario.load({STEP!r}, ['simulation.duration=100000'])).run(log=False)")
        self.assertLess(delay, 0.2)


class Yaml(Case):
    """6, 9. An alias bomb, a control character, a position off the map."""

    def test_a_billion_laughs_is_refused_at_once(self):
        bomb = self.out("bomb.yaml")
        with open(bomb, "w") as fh:
            fh.write(BOMB)
        r = slung("run", bomb, "--no-log", "--out", self.out("o"), timeout=10)
        self.assert_clear_error(r, "expands to more than")
        # as the value of a known field, and of an unknown key
        with open(bomb, "w") as fh:
            fh.write(BOMB.replace("i: &i", "load:\n  length: &i"))
        r = slung("run", bomb, "--no-log", "--out", self.out("o"), timeout=10)
        self.assert_clear_error(r, "expands to more than")
        r = slung("run", STEP, "--no-log", "--out", self.out("o"), "--set",
                  "load.length=" + BOMB.replace("\n", ", ").join("{}"), timeout=10)
        self.assertEqual(r.returncode, 2, r.stderr)

    def test_control_characters_are_escaped_in_messages(self):
        for text in ("load:\n  length: 3\0\n", "load:\n  length: \"3\x01\x1b[2J\"\n", "name: \"a\x07b\"\nbogus\x08: 1\n"):
            with self.subTest(text=text):
                path = self.out("c.yaml")
                with open(path, "w") as fh:
                    fh.write(text)
                r = slung("run", path, "--no-log", "--out", self.out("o"))
                self.assert_clear_error(r)
        r = slung("run", STEP, "--no-log", "--out", self.out("o"), "--set", "load.length=\x1b[31m3")
        self.assert_clear_error(r, "\\x1B[31m3")

    def test_waypoints_and_positions_are_bounded(self):
        for field, value in (("mission.step", "[1e300,0,0]"), ("simulation.initial.position", "[0,0,-2e6]")):
            with self.subTest(field=field):
                r = slung("run", STEP, "--no-log", "--out", self.out("o"), "--set", f"{field}={value}")
                self.assert_clear_error(r, field, "[-1e+06, 1e+06]")
        path = self.out("w.yaml")
        with open(path, "w") as fh:
            fh.write("mission: {type: waypoints, waypoints: [[0, 0, -10], [1e300, 0, -10]]}\n")
        r = slung("run", path, "--no-log", "--out", self.out("o"))
        self.assert_clear_error(r, "mission.waypoints[1]")

    def test_python_from_yaml_refuses_the_bomb(self):
        code = f"import slung\ntry:\n    slung.Scenario.from_yaml({BOMB!r})\nexcept ValueError as e:\n    print('refused', e)\n"
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=10)
        self.assertIn("refused", r.stdout, r.stderr)
        self.assertIn("expands to more than", r.stdout)


class ScriptData(html.parser.HTMLParser):
    """The replay page's JSON data block and every href, as a browser's tokenizer finds them."""

    def __init__(self):
        super().__init__()
        self.data, self.hrefs, self._in = None, [], False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "script" and attrs.get("id") == "slung-data":
            self._in = True
        if tag == "a" and "href" in attrs:
            self.hrefs.append(attrs["href"])

    def handle_endtag(self, tag):
        if tag == "script":
            self._in = False

    def handle_data(self, data):
        if self._in:
            self.data = (self.data or "") + data


class Report(Case):
    """7. Every path and name escaped for where it lands; the plotter parses no names."""

    def plot(self, run_dir, **kw):
        return slung("plot", run_dir, env={**os.environ, "MPLBACKEND": "Agg"}, timeout=300, **kw)

    def test_a_folder_named_like_a_script_url_stays_a_relative_link(self):
        root = self.out("res")
        os.makedirs(os.path.join(root, "javascript:alert(1)"))
        r = slung("run", STEP, "--out", os.path.join(root, "javascript:alert(1)"), "--set", "simulation.duration=3")
        self.assertEqual(r.returncode, 0, r.stderr)
        r = self.plot(root)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        page = ScriptData()
        with open(os.path.join(root, "index.html")) as fh:
            page.feed(fh.read())
        self.assertTrue(page.hrefs)
        for href in page.hrefs:
            self.assertTrue(href.startswith("./"), href)
            self.assertNotIn(":", href)

    def test_a_name_with_a_comment_and_a_script_tag_keeps_the_data_block_whole(self):
        name = "x<!--<script>alert(1)</script>&"
        path = self.out("s.yaml")
        with open(path, "w") as fh:
            fh.write(f"name: {json.dumps(name)}\nsimulation: {{duration: 3}}\n")
        run_dir = self.out("run")
        self.assertEqual(slung("run", path, "--out", run_dir).returncode, 0)
        r = self.plot(run_dir)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(run_dir, "figures", "replay.html")) as fh:
            text = fh.read()
        page = ScriptData()
        page.feed(text)
        self.assertIsNotNone(page.data)
        self.assertNotIn("<", page.data)
        json.loads(page.data)  # the whole block, as the page reads it

    def test_a_folder_with_an_equals_sign_is_plotted(self):
        run_dir = self.out("G_d=0.4")
        self.assertEqual(slung("run", STEP, "--out", run_dir, "--set", "simulation.duration=3").returncode, 0)
        r = self.plot(run_dir)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)  # before: exit 2
        self.assertTrue(os.path.isfile(os.path.join(run_dir, "index.html")))


class Options(Case):
    """8. analyze / tune / sweep options refused before any output, with cost warnings."""

    def test_speeds_and_factors_out_of_range_write_nothing(self):
        out = self.out("a")
        for speed in ("nan", "inf", "-inf", "1e308"):
            with self.subTest(speed=speed):
                r = slung("analyze", FLIGHT, "--out", out, "--speed", speed)
                self.assert_clear_error(r, "--speed", out=out)
        for opt in ("--gain-factor", "--delay-factor"):
            with self.subTest(opt=opt):
                r = slung("tune", FLIGHT, "--out", out, opt, "inf")
                self.assert_clear_error(r, opt, out=out)
        for points in ("1000000000", "1000", "2"):
            with self.subTest(points=points):
                r = slung("analyze", FLIGHT, "--out", out, "--map", "--map-points", points)
                self.assert_clear_error(r, "--map-points", out=out)
        r = slung("sweep", STEP, "--out", out, "--runs", "1", "--best", "swing_peak_deg", "--best-count", "-1")
        self.assert_clear_error(r, "--best-count", out=out)

    def test_a_long_analysis_is_warned_of_before_it_runs(self):
        # 201 points a map axis: about 40,000 linearizations. The warning comes after one
        # linearization is timed, before the analysis proper; the run is then stopped
        p = subprocess.Popen([CLI, "analyze", FLIGHT, "--out", self.out("a"), "--set", "damping.mode=zv+df+sigmoid",
                              "--map", "--map-points", "201"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        try:
            line = p.stderr.readline()
        finally:
            p.kill()
            p.communicate()
        self.assertIn("warning: this analysis will take about", line)
        self.assertIn("linearizations", line)


class Statuses(Case):
    """9. A run that completes with the load beyond a stated swing, or saturated beyond a
    stated time, says so (exit 5)."""

    def test_the_swing_and_the_saturation_are_stated(self):
        out = self.out("s")
        r = slung("run", STEP, "--no-log", "--out", out, "--set", "analysis.swing_exceeded_deg=5")
        self.assertEqual(r.returncode, 5, r.stdout + r.stderr)
        with open(os.path.join(out, "summary.json")) as fh:
            s = json.load(fh)
        self.assertEqual(s["status"], "swing_exceeded")
        self.assertIn("analysis.swing_exceeded_deg", s["status_reason"])
        r = slung("run", FLIGHT, "--no-log", "--out", out, "--set", "analysis.saturated_time_s=0",
                  "--set", "controller.attitude.max_tilt_deg=5")
        self.assertEqual(r.returncode, 5, r.stdout + r.stderr)
        with open(os.path.join(out, "summary.json")) as fh:
            self.assertEqual(json.load(fh)["status"], "saturated")
        # the defaults leave every shipped scenario completed
        r = slung("run", STEP, "--no-log", "--out", out)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

    def test_the_benchmarks_worst_combination_is_not_completed(self):
        # geometric with zv+df+sigmoid as flown: an 80 deg peak and 43 s at the tilt limit,
        # reported completed before
        out = self.out("g")
        r = slung("run", FLIGHT, "--no-log", "--out", out, "--set", "controller.type=geometric",
                  "--set", "damping.mode=zv+df+sigmoid")
        self.assertEqual(r.returncode, 5, r.stdout + r.stderr)
        with open(os.path.join(out, "summary.json")) as fh:
            self.assertIn(json.load(fh)["status"], ("swing_exceeded", "saturated", "diverged", "unstable"))


def frame(msgid, seq, fields, sysid=1, compid=1):
    """One MAVLink v2 frame, laid out here (mavpeer's table of CRC_EXTRA and layouts)."""
    extra, fmt = mavpeer.MESSAGES[msgid]
    payload = struct.pack(fmt, *fields)
    header = struct.pack("<BBBBBBB", len(payload), 0, 0, seq & 0xFF, sysid, compid, msgid & 0xFF) + \
        struct.pack("<H", msgid >> 8)
    crc = mavpeer.crc16(bytes([extra]), mavpeer.crc16(header + payload))
    return b"\xfd" + header + payload + struct.pack("<H", crc)


class Scripted(Case):
    """fly against a scripted UDP autopilot (no tests of its own)."""

    def fly_udp(self, script, *extra, duration="4", signal_after=None):
        port = free_port()
        peer = mavpeer.Peer(port)
        th = threading.Thread(target=lambda: (peer.wait_for_fly(), script(peer)), daemon=True)
        th.start()
        out = self.last_out = self.out("fly%d" % port)
        p = subprocess.Popen([CLI, "fly", STEP, "--connect", f"udp:127.0.0.1:{port}", "--out", out, "--duration",
                              duration, *extra], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if signal_after is not None:
            time.sleep(signal_after)
            p.send_signal(signal.SIGTERM)
        text, _ = p.communicate(timeout=60)
        th.join(timeout=30)
        peer.close()
        with open(os.path.join(out, "fly.json")) as fh:
            rep = json.load(fh)
        return p.returncode, rep, peer, text


class Review(Scripted):
    """The independent hostile review of issue 24 (someone reading only the docs and --help):
    each case it found, reproduced."""

    def test_true_state_sent_faster_than_read_is_old_state(self):
        # review 1: a TCP vehicle sends true frames, stamped as sent, faster than fly reads
        # (its 32 KiB a step): before, fly flew on a state 2.5 s old, `completed`, exit 0,
        # and held 7.5 m behind. The vehicle's own stamps show the backlog
        port = free_tcp_port()
        peer = mavpeer.TcpPeer(port)
        out = self.out("backlog")
        p = subprocess.Popen([CLI, "fly", STEP, "--connect", f"tcp:127.0.0.1:{port}", "--out", out, "--duration",
                              "10", "--start-here"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        peer.wait_for_fly()
        boot = time.monotonic()

        def script():
            peer.sock.setblocking(True)
            peer.sock.settimeout(1.0)
            seq, k = 0, 0
            while p.poll() is None and time.monotonic() - boot < 15:
                ms = int((time.monotonic() - boot) * 1000) + 1
                n = 3.0 * ms / 1000.0  # moving north at 3 m/s
                batch = frame(0, seq, (4, 2, 3, 0x89, 4, 3)) if k % 10 == 0 else b""
                batch += frame(32, seq + 1, (ms, n, 0.0, -10.0, 3.0, 0.0, 0.0))
                batch += frame(30, seq + 2, (ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
                batch += frame(250, seq + 3, (ms * 1000, 0.0, 0.0, 0.0, b"LOAD_ANG\0\0"))
                seq += 4
                k += 1
                try:  # the same frames again and again: far more than fly reads a step
                    peer.sock.sendall(batch * (1 if k < 100 else 400))
                except (socket.timeout, OSError):
                    pass
                if k < 100:
                    time.sleep(0.02)  # 2 s of an ordinary vehicle first

        th = threading.Thread(target=script, daemon=True)
        th.start()
        text, _ = p.communicate(timeout=60)
        th.join(timeout=20)
        peer.close()
        with open(os.path.join(out, "fly.json")) as fh:
            rep = json.load(fh)
        self.assertEqual(p.returncode, 4, text)
        # the frames it reads are repeats (refreshing nothing) or late: either way the state
        # is old within the link timeout of the flood's start, 2 s in
        self.assertIn(rep["stop_reason"], ("bad data (state samples rejected)", "link lost (no state)"))
        self.assertLess(rep["stopped_at_s"], 2.0 + 0.5 + 0.5)
        self.assertGreater(rep["repeated_samples"] + rep["late_samples"], 0)
        self.assertEqual(rep["on_stop"]["sent"], "nothing")

    def test_a_frozen_stream_of_repeated_frames_is_no_state(self):
        # review 2: the vehicle resends its last LOCAL_POSITION_NED and ATTITUDE (same
        # time_boot_ms) from 2 s on: before, 4 s of set-points on frozen data, exit 0
        def script(peer):
            peer.play(2.0, mavpeer.hover)
            ms = int((time.monotonic() - peer.boot) * 1000)
            t0 = time.monotonic()
            k = 0
            while time.monotonic() - t0 < 3.0:
                if k % 5 == 0:
                    peer.heartbeat(4)
                peer.send(32, ms, 0.0, 0.0, -10.0, 0.0, 0.0, 0.0)
                peer.send(30, ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
                peer.send(250, int((time.monotonic() - peer.boot) * 1e6), 0.0, 0.0, 0.0, b"LOAD_ANG\0\0")
                k += 1
                time.sleep(0.02)
        rc, rep, _, text = self.fly_udp(script, duration="6")
        self.assertEqual(rc, 4, text)
        self.assertEqual(rep["stop_reason"], "link lost (no state)")
        self.assertLess(rep["stopped_at_s"], 2.0 + 0.5 + 0.2)
        self.assertGreaterEqual(rep["repeated_samples"], 25)  # 0.5 s of two streams at 50 Hz

    def test_a_control_rate_below_1_hz_does_not_crash(self):
        # review 3: SIGFPE (a heartbeat every control_rate steps, rounded to 0)
        rc, rep, _, text = self.fly_udp(lambda peer: peer.play(3.0, mavpeer.hover), "--set",
                                        "simulation.control_rate=0.5", "--set", "simulation.plant_rate=100",
                                        duration="2")
        self.assertIn(rc, (0, 4, 5), text)
        self.assertNotEqual(rc, -8)
        port = free_port()
        r = slung("sitl", STEP, "--listen", f"udp:127.0.0.1:{port}", "--duration", "1", "--set",
                  "simulation.control_rate=0.5", "--set", "simulation.plant_rate=100", timeout=30)
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_px4_gets_no_set_point_while_slung_sees_no_state(self):
        # review 4: in OFFBOARD with heartbeats only, 139 hover set-points went out
        def script(peer):
            t0 = time.monotonic()
            while time.monotonic() - t0 < 2.5:
                peer.heartbeat(6 << 16)
                time.sleep(0.1)
        rc, rep, peer, text = self.fly_udp(script, "--set", "flight.autopilot=px4", "--start-timeout", "2")
        self.assertEqual(rc, 3, text)
        self.assertEqual([m for m, *_ in peer.received if m == 82], [])
        self.assertEqual(rep["hover_setpoints_before_start"], 0)
        self.assertEqual(rep["run_status"], "not started")

    def test_no_hold_at_a_position_that_is_not_where_the_vehicle_is(self):
        # review 5: state stops at 2 s, SIGTERM at 2.8 s with a 2 s link timeout: before, a
        # hold 0.8 s (at speed, metres) behind. A hold needs a state 0.25 s old or newer
        def script(peer):
            t0 = time.monotonic()
            peer.play(2.0, lambda p, t: p.state(t, p=(3.0 * t, 0.0, -10.0), v=(3.0, 0.0, 0.0)))
            peer.play(2.0, mavpeer.hover, with_state=False)
        rc, rep, peer, text = self.fly_udp(script, "--link-timeout", "2", "--start-here", signal_after=3.0)
        self.assertEqual(rc, 4, text)
        self.assertEqual(rep["stop_reason"], "interrupted")
        self.assertEqual(rep["on_stop"]["sent"], "nothing")
        self.assertIn("no fresh state", rep["on_stop"]["why"])
        self.assertEqual([m for m, *_ in peer.received if m == 84], [])

    def test_an_interrupted_start_reports_no_run(self):
        # review 6: a refusal wrote run_status "completed"; an interrupted start printed a table
        port = free_port()
        out = self.out("int")
        p = subprocess.Popen([CLI, "fly", STEP, "--connect", f"udp:127.0.0.1:{port}", "--start-timeout", "60",
                              "--out", out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        text, _ = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 4, text)
        self.assertNotIn("completed", text)
        with open(os.path.join(out, "fly.json")) as fh:
            self.assertEqual(json.load(fh)["run_status"], "not started")

    def test_a_flight_that_saturates_to_its_end_exits_5(self):
        # review 7: the vehicle never moves, the set-point sits at its tilt limit: before,
        # "completed", exit 0
        rc, rep, _, text = self.fly_udp(lambda peer: peer.play(5.0, mavpeer.hover), "--set",
                                        "analysis.saturated_time_s=1", duration="4")
        self.assertEqual(rc, 5, text)
        self.assertEqual(rep["stop_reason"], "completed")
        self.assertEqual(rep["run_status"], "saturated")
        with open(os.path.join(self.last_out, "summary.json")) as fh:
            s = json.load(fh)
        self.assertIsNotNone(s["status_time_s"])

    def test_addresses_take_no_trailing_text_nor_print_control_characters(self):
        # review 8: "udp:127.0.0.1:15401abc;rm -rf" flew on port 15401
        for address in ("udp:127.0.0.1:15401abc;rm -rf", "udp:127.0.0.1:15401 ", "udp:127.0.0.1:154\n00",
                        "udp:127.0.0.1:15402\x1b]0;pwned\x07"):
            with self.subTest(address=address):
                r = slung("fly", STEP, "--connect", address, "--out", self.out("a"))
                self.assert_clear_error(r)
                r = slung("sitl", STEP, "--listen", address)
                self.assert_clear_error(r)
                r = slung("physics", STEP, "--listen", address)
                self.assert_clear_error(r)

    def test_plot_of_a_short_or_broken_log_is_one_line(self):
        # review 9: a 0.1 s run gave a 15-line traceback (welch: need at least 8 samples)
        run_dir = self.out("short")
        self.assertEqual(slung("run", STEP, "--out", run_dir, "--set", "simulation.duration=0.1").returncode, 0)
        r = slung("plot", run_dir, env={**os.environ, "MPLBACKEND": "Agg"}, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotIn("Traceback", r.stderr)
        for line in r.stderr.splitlines():
            self.assertTrue(line.startswith("slung plot: warning:"), line)
        with open(os.path.join(run_dir, "log.csv")) as fh:
            head = fh.read().splitlines()[:3]
        with open(os.path.join(run_dir, "log.csv"), "w") as fh:
            fh.write("\n".join(head) + "\n1,2\n")  # a row cut short
        r = slung("plot", run_dir, env={**os.environ, "MPLBACKEND": "Agg"}, timeout=300)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)

    def test_a_killed_run_leaves_no_temporary_behind_the_next(self):
        # review 10: log.csv.tmp-PID of a killed run stayed next to the next run's outputs
        run_dir = self.out("killed")
        os.makedirs(run_dir)
        stale = os.path.join(run_dir, "log.csv.tmp-999999999")
        with open(stale, "w") as fh:
            fh.write("x" * 1000)
        self.assertEqual(slung("run", STEP, "--out", run_dir, "--set", "simulation.duration=1").returncode, 0)
        self.assertFalse(os.path.exists(stale))

    def test_an_unstamped_still_load_is_no_lost_link(self):
        # review 11: LOAD_ANG with time_usec 0 and a still load read as repeats: `link lost`
        rc, rep, _, text = self.fly_udp(lambda peer: peer.play(4.0, lambda p, t: p.state(t, stamp=0.0)),
                                        duration="3")
        self.assertEqual(rc, 0, text)
        self.assertEqual(rep["stop_reason"], "completed")

    def test_names_with_control_characters_are_refused(self):
        # review 12: an escape sequence and a newline went to the results table raw
        for name in ("a\x1b[31mRED", "a\nb"):
            with self.subTest(name=name):
                r = slung("run", STEP, "--no-log", "--out", self.out("n"), "--set", "name=" + json.dumps(name))
                self.assert_clear_error(r, "control characters")

    def test_smaller_findings(self):
        # review 13: physics that served nothing exits 3; a compare whose none failed makes no
        # ratio of its hidden metrics
        port = free_port()
        r = slung("physics", STEP, "--listen", f"udp:127.0.0.1:{port}", "--idle-timeout", "1", timeout=30)
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        r = slung("compare", STEP, "--modes", "none,zv", "--no-log", "--out", self.out("c"), "--set",
                  "analysis.swing_exceeded_deg=15")
        self.assertEqual(r.returncode, 5, r.stdout)
        rows = [line.split() for line in r.stdout.splitlines() if line.startswith(("none", "zv "))]
        self.assertEqual(len(rows), 2, r.stdout)
        for row in rows:
            self.assertEqual(row[-2], "-", row)  # resid/none_%


class ReviewTwo(Scripted):
    """The second round of that review, after the fixes: unstamped and stuck stamps, a
    disarmed vehicle."""

    def test_unstamped_state_is_refused(self):
        # a vehicle that stamps its state 0: a frozen or backlogged stream would not show
        def unstamped(peer):
            t0 = time.monotonic()
            k = 0
            while time.monotonic() - t0 < 3.0:
                if k % 5 == 0:
                    peer.heartbeat(4)
                peer.send(32, 0, 0.0, 0.0, -10.0, 0.0, 0.0, 0.0)
                peer.send(30, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
                peer.send(250, int((time.monotonic() - peer.boot) * 1e6), 0.0, 0.0, 0.0, b"LOAD_ANG\0\0")
                k += 1
                time.sleep(0.02)
        rc, rep, peer, text = self.fly_udp(unstamped, "--start-timeout", "2")
        self.assertEqual(rc, 3, text)
        self.assertEqual([m for m, *_ in peer.received if m == 82], [])
        self.assertGreater(rep["late_samples"], 50)

        # stamped, then 0 from 2 s on: the flight stops within the link timeout
        def then_zero(peer):
            peer.play(2.0, mavpeer.hover)
            unstamped(peer)
        rc, rep, peer, text = self.fly_udp(then_zero, duration="5")
        self.assertEqual(rc, 4, text)
        self.assertLess(rep["stopped_at_s"], 2.0 + 0.5 + 0.2)
        self.assertEqual(rep["on_stop"]["sent"], "nothing")

    def test_a_load_stamp_stuck_after_moving_refreshes_nothing(self):
        def stuck(peer):
            peer.play(2.0, mavpeer.hover)
            frozen = time.monotonic() - peer.boot
            peer.play(2.0, lambda p, t: p.state(t, angles=(0.01 * t, 0.0), stamp=frozen))
        rc, rep, _, text = self.fly_udp(stuck, duration="5")
        self.assertEqual(rc, 4, text)
        self.assertEqual(rep["stop_reason"], "link lost (no load angles)")
        self.assertLess(rep["stopped_at_s"], 2.0 + 0.5 + 0.2)

    @staticmethod
    def disarmed_for(peer, seconds):
        """GUIDED, custom mode in force, but not armed (base_mode 0x09), with its state"""
        t0 = time.monotonic()
        k = 0
        while time.monotonic() - t0 < seconds:
            if k % 5 == 0:
                peer.send(0, 4, 2, 3, 0x09, 4, 3)
            peer.state(time.monotonic() - t0)
            k += 1
            time.sleep(0.02)

    def test_a_disarmed_vehicle_is_not_commanded(self):
        def disarmed(peer):
            self.disarmed_for(peer, 3.0)
        rc, rep, peer, text = self.fly_udp(disarmed, "--start-timeout", "2")
        self.assertEqual(rc, 3, text)
        self.assertIn("not armed", rep["stop_reason"])
        self.assertEqual([m for m, *_ in peer.received if m == 82], [])

        # disarmed in flight: a stop, no hold
        def disarms(peer):
            peer.play(2.0, mavpeer.hover)
            self.disarmed_for(peer, 2.0)
        rc, rep, peer, text = self.fly_udp(disarms, duration="5")
        self.assertEqual(rc, 4, text)
        self.assertTrue(rep["stop_reason"].startswith("disarmed"), rep["stop_reason"])
        self.assertEqual(rep["on_stop"]["sent"], "nothing")


if __name__ == "__main__":
    unittest.main()
