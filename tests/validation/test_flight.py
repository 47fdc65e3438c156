#!/usr/bin/python3
"""The flight bridge end to end (issue #7): `slung fly` against `slung sitl` over UDP on
127.0.0.1, run 10 times faster than real time. Needs SLUNG_CLI."""
import csv
import json
import os
import struct
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from netutil import free_port  # noqa: E402
import mavpeer  # noqa: E402
import threading  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
SPEED = "10"




class Flight(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_flight_test_")
        self.procs = []

    def tearDown(self):
        for p in self.procs:
            p.kill()
            p.wait()

    def sitl(self, scenario, port, *extra):
        p = subprocess.Popen([SLUNG, "sitl", scenario, "--listen", f"udp:127.0.0.1:{port}", "--speedup", SPEED, *extra],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.procs.append(p)
        self.assertIn("sitl:", p.stdout.readline())
        return p

    def fly(self, scenario, port, out, *extra):
        return subprocess.run([SLUNG, "fly", scenario, "--connect", f"udp:127.0.0.1:{port}", "--speedup", SPEED,
                               "--out", out, *extra], capture_output=True, text=True, timeout=300)

    def fly_undisturbed(self, scenario, out, sitl_extra=(), fly_extra=()):
        """a sitl + fly pair at SPEED, flown again (at most 3 tries) when the host starved it:
        both processes run free on the wall clock, so a machine too busy to wake them on time
        (measured here: loop jitter p99 0.19 ms; seen on a loaded CI host: p99 130 ms and a
        stop for "link lost" after 2.9 s) says nothing of the bridge. A try counts as starved
        when fly woke late (loop jitter p99 over one control period of wall time, 20 ms /
        SPEED, or one stall of 5 periods that the deadline watchdog stopped as a loop
        overrun: 10 ms at 10x, seen once on a fresh CI build) while its own steps stayed short (compute max under 5 periods; measured: 0.6
        ms unloaded, 0.13 ms beside six busy loops): a bridge that stalls in its own step is
        not starved, and fails. The third try is asserted
        whatever happened, so a failure that repeats still fails; each retry is printed"""
        period_us = 0.02 / float(SPEED) * 1e6
        for attempt in range(3):
            port = free_port()
            self.sitl(scenario, port, *sitl_extra)
            r = self.fly(scenario, port, out, *fly_extra)
            try:
                with open(os.path.join(out, "fly.json")) as fh:
                    report = json.load(fh)
                p99 = report["loop_jitter_us"]["p99"]
                compute = report["loop_compute_us"]["max"]
                overrun = str(report.get("stop_reason", "")).startswith("loop overrun")
            except (OSError, KeyError, ValueError):
                return r
            woke_late = p99 > period_us or overrun  # late all along, or once for 5 periods
            if not woke_late or compute >= 5 * period_us or attempt == 2:
                return r
            self.procs[-1].kill()  # this try's vehicle
            print(f"\nRETRY: the host starved try {attempt + 1} (loop jitter p99 {p99:.0f} us, period "
                  f"{period_us:.0f} us, overrun {overrun}, compute max {compute:.0f} us); flying it again",
                  file=sys.stderr)

    def fly_scripted(self, scenario, port, peer, script, name):
        """fly in real time against a scripted autopilot (script runs on its own thread);
        returns the completed process and the output folder"""
        th = threading.Thread(target=script)
        th.start()
        out = os.path.join(self.tmp, name)
        r = subprocess.run([SLUNG, "fly", scenario, "--connect", f"udp:127.0.0.1:{port}", "--out", out,
                            "--link-timeout", "0.5"], capture_output=True, text=True, timeout=60)
        th.join()
        peer.close()
        return r, out

    def reference(self, scenario, out, *sets):
        r = subprocess.run([SLUNG, "run", scenario, "--set", "plant.type=attitude_loop", *sets, "--no-log", "--out", out],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "summary.json")) as fh:
            return json.load(fh)

    def check_against_run(self, name, *sets):
        # the same controller flies the same vehicle; over the link each control step sees
        # the state of the previous vehicle step (one period, 20 ms, of extra latency) in
        # float32, so the metrics agree to a few %: tolerances 15 % on the tracking error,
        # 5 % on the swing, 2 cm at the end
        scenario = os.path.join(ROOT, "scenarios", name)
        out = os.path.join(self.tmp, "fly")
        r = self.fly_undisturbed(scenario, out, fly_extra=sets)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("completed", r.stdout)
        with open(os.path.join(out, "summary.json")) as fh:
            flown = json.load(fh)
        ref = self.reference(scenario, os.path.join(self.tmp, "ref"), *sets)
        for key, rel in (("tracking_error_mean_m", 0.15), ("tracking_error_rms_m", 0.15), ("swing_peak_deg", 0.05),
                         ("swing_rms_deg", 0.05)):
            self.assertAlmostEqual(flown[key], ref[key], delta=rel * ref[key], msg=key)
        self.assertLess(abs(flown["final_position_error_m"] - ref["final_position_error_m"]), 0.02)
        with open(os.path.join(out, "fly.json")) as fh:
            fly = json.load(fh)
        self.assertEqual(fly["setpoints_sent"], flown["samples"])
        with open(os.path.join(out, "log.csv")) as fh:
            self.assertTrue(fh.readline().startswith("t_s,p_n_m"))  # the columns of slung run

    def test_step_matches_the_in_process_run(self):
        self.check_against_run("step.yaml")

    def test_figure8_matches_the_in_process_run(self):
        self.check_against_run("figure8.yaml")

    def test_without_a_payload_sensor_on_the_imu(self):
        # issue 13: a vehicle with no load-angle encoders (sitl --no-load-sensor) flown with
        # the swing estimator on HIGHRES_IMU and ATTITUDE. The bridge's swing metrics are
        # then the estimate's (it has no truth), the in-process run's the truth's; with the
        # link's extra period of latency and float32 the damped step agrees with the
        # in-process run on the estimate to 15 % on tracking, 10 % on the swing (measured:
        # tracking 0.0308 m both, swing peak 10.28 against 9.97 deg, RMS 2.10 against 2.11)
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        sets = ("--set", "estimator.type=imu", "--set", "damping.mode=zv+df+sigmoid")
        out = os.path.join(self.tmp, "fly_imu")
        r = self.fly_undisturbed(scenario, out, ("--no-load-sensor",), sets)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(out, "summary.json")) as fh:
            flown = json.load(fh)
        ref = self.reference(scenario, os.path.join(self.tmp, "ref_imu"), *sets)
        print("\nflown on the IMU / in process:", {k: (round(flown[k], 4), round(ref[k], 4)) for k in (
            "tracking_error_mean_m", "swing_peak_deg", "swing_rms_deg")})
        for key, rel in (("tracking_error_mean_m", 0.15), ("tracking_error_rms_m", 0.15),
                         ("swing_peak_deg", 0.10), ("swing_rms_deg", 0.10)):
            self.assertAlmostEqual(flown[key], ref[key], delta=rel * ref[key], msg=key)
        with open(os.path.join(out, "fly.json")) as fh:
            fly = json.load(fh)
        self.assertEqual(fly["rejected_samples"]["imu"], 0)
        self.assertEqual(fly["setpoints_sent"], flown["samples"])
        # flight.tlog: every frame both ways, nothing left out; read back by slung dump (fly's
        # own heartbeats, system 255, and the vehicle's, system 1; one SET_ATTITUDE_TARGET per
        # set-point is not among the messages dump prints, its HIGHRES_IMU are) and estimated
        self.assertEqual(fly["tlog"]["left_out"], 0)
        tlog = os.path.join(out, "flight.tlog")
        dump = subprocess.run([SLUNG, "dump", tlog, "HEARTBEAT"], capture_output=True, text=True)
        self.assertEqual(dump.returncode, 0, dump.stderr)
        systems = {line.split(",")[1] for line in dump.stdout.splitlines()[1:]}
        self.assertEqual(systems, {"1", "255"})
        imu = subprocess.run([SLUNG, "dump", tlog, "HIGHRES_IMU"], capture_output=True, text=True)
        self.assertGreater(len(imu.stdout.splitlines()), flown["samples"] // 2)
        est = subprocess.run([SLUNG, "estimate", tlog, "--scenario", scenario, *sets, "--out",
                              os.path.join(self.tmp, "est_imu")], capture_output=True, text=True)
        self.assertEqual(est.returncode, 0, est.stderr)
        self.assertIn("MAVLink telemetry log", est.stdout)
        # the paper's encoders are what the default needs: against this vehicle fly refuses
        port = free_port()
        self.sitl(scenario, port, "--no-load-sensor")
        r = self.fly(scenario, port, os.path.join(self.tmp, "fly_enc"), "--start-timeout", "1")
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("load-angle data", r.stdout + r.stderr)

    def test_the_baselines_fly_over_the_link_as_in_process(self):
        # fly takes any controller.type
        for c in ("lqr", "geometric"):
            with self.subTest(controller=c):
                self.check_against_run("step.yaml", "--set", f"controller.type={c}")
        # ardupilot_slung reads the payload velocity that the bridge derives from the load
        # angles and their rates (sitl sends no payload GNSS) and differences it at 10 Hz: a
        # second derivative of the angles, so the link's one period (20 ms) of extra latency
        # shows more in its swing than in the other laws'. Measured here (5 runs with three
        # busy loops beside them): tracking within 0.6 %, peak swing 5-6 % and swing RMS
        # 11-13 % above the in-process run. Tolerances: tracking 15 % (as above), swing 20 %
        with self.subTest(controller="ardupilot_slung"):
            scenario = os.path.join(ROOT, "scenarios", "step.yaml")
            out = os.path.join(self.tmp, "fly_ap")
            sets = ("--set", "controller.type=ardupilot_slung")
            r = self.fly_undisturbed(scenario, out, fly_extra=sets)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with open(os.path.join(out, "summary.json")) as fh:
                flown = json.load(fh)
            with open(os.path.join(out, "fly.json")) as fh:
                self.assertEqual(json.load(fh)["setpoints_sent"], flown["samples"])
            self.assertEqual(flown["controller"], "ardupilot_slung")
            ref = self.reference(scenario, os.path.join(self.tmp, "ref_ap"), *sets)
            for key, rel in (("tracking_error_mean_m", 0.15), ("tracking_error_rms_m", 0.15),
                             ("swing_peak_deg", 0.20), ("swing_rms_deg", 0.20)):
                self.assertAlmostEqual(flown[key], ref[key], delta=rel * ref[key], msg=key)

    def test_a_cut_link_stops_commanding_within_the_limit(self):
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        self.sitl(scenario, port, "--duration", "10")  # the vehicle goes silent at 15 s
        r = self.fly(scenario, port, os.path.join(self.tmp, "cut"), "--link-timeout", "0.5")
        self.assertEqual(r.returncode, 4, r.stdout + r.stderr)
        fly = json.load(open(os.path.join(self.tmp, "cut", "fly.json")))
        self.assertEqual(fly["stop_reason"], "link lost (no state)")
        # the vehicle fell silent after its last state message; the data are stale 0.5 s later
        # and fly notices at the next control step (20 ms), +1 step for the tick the message
        # was read in
        self.assertGreater(fly["stopped_at_s"], 10.0)
        gap = fly["stopped_at_s"] - fly["last_state_at_s"]
        self.assertGreater(gap, 0.5)
        self.assertLessEqual(gap, 0.5 + 3 * 0.02 + 1e-9)  # one more step of slack for scheduling

    def test_data_gone_stale_during_a_long_start_stop_at_once(self):
        # a scripted autopilot: 2 s of state in LOITER (fly waits), 1.5 s of silence but for
        # heartbeats, then heartbeats in GUIDED. Fly may start (it has seen data) but the data
        # are 1.5 s old, so it must stop at its first steps, not 1.5 s into the flight
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        peer = mavpeer.Peer(port)

        def script():
            peer.wait_for_fly()
            peer.play(2.0, mavpeer.hover, custom_mode=5)
            peer.play(1.5, mavpeer.hover, custom_mode=5, with_state=False)
            peer.play(2.0, mavpeer.hover, custom_mode=4, with_state=False)

        r, out = self.fly_scripted(scenario, port, peer, script, "stale")
        # issue 33: the start check asks for fresh data (the latest within the link timeout,
        # 5 a second), so stale data are refused before the first set-point (exit 3); before
        # that fix fly started and stopped at its first step (exit 4), and before issue 15's
        # 2.5 s into the flight
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        with open(os.path.join(out, "fly.json")) as fh:
            fly = json.load(fh)
        self.assertIn("refused: the state stopped arriving", fly["stop_reason"])
        self.assertEqual(fly["setpoints_sent"], 0)

    def test_the_vehicle_is_the_autopilot_not_the_payload_simulator(self):
        # issue 16: ArduPilot's SIM_SlungPayload is its own MAVLink system (2/35, type AIRSHIP,
        # autopilot MAV_AUTOPILOT_INVALID), and ArduPilot forwards its HEARTBEAT on every link.
        # Its heartbeat first, then the vehicle's (1/1, GUIDED) with state for 3 s: fly must take
        # 1/1 as the vehicle, start, and stop when the state ends. Before: it took 2/35 and
        # refused, "custom mode 0, not the guided mode 4" (exit 3)
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        peer = mavpeer.Peer(port)

        def script():
            peer.wait_for_fly()
            peer.sysid, peer.compid = 2, 35
            for _ in range(3):
                peer.send(0, 0, 7, 8, 0, 4, 3)  # HEARTBEAT: custom_mode 0, AIRSHIP, INVALID
                peer.send(30, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # its all-zero ATTITUDE
            peer.sysid, peer.compid = 1, 1
            peer.play(3.0, mavpeer.hover, custom_mode=4)

        r, out = self.fly_scripted(scenario, port, peer, script, "payload_first")
        self.assertEqual(r.returncode, 4, r.stdout + r.stderr)
        with open(os.path.join(out, "fly.json")) as fh:
            fly = json.load(fh)
        self.assertEqual(fly["stop_reason"], "link lost (no state)")
        self.assertGreater(fly["setpoints_sent"], 50)  # it flew, on 1/1's state

    def test_it_asks_the_vehicle_for_the_streams_it_needs(self):
        # issue 16: ArduPilot sends LOCAL_POSITION_NED and ATTITUDE on a link only once asked
        # (MAV_CMD_SET_MESSAGE_INTERVAL). A vehicle that sends heartbeats alone for 1.5 s: fly
        # asks it for both at the control rate (interval 20000 us), addressed to it, and stops
        # asking once they stream
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        peer = mavpeer.Peer(port)

        def script():
            peer.wait_for_fly()
            peer.play(1.5, mavpeer.hover, custom_mode=4, with_state=False)
            before = len(peer.received)
            peer.play(2.0, mavpeer.hover, custom_mode=4)
            peer.asked_after = [f for f in peer.received[before + 50:] if f[0] == 76]

        r, out = self.fly_scripted(scenario, port, peer, script, "streams")
        asks = [struct.unpack("<7fHBBB", bytes(p[:33]).ljust(33, b"\0")) for m, _, _, p in peer.received if m == 76]
        asks = [a for a in asks if a[7] == 511]
        self.assertTrue(any(a[0] == 32 for a in asks), asks)  # LOCAL_POSITION_NED
        self.assertTrue(any(a[0] == 30 for a in asks), asks)  # ATTITUDE
        for a in asks:
            self.assertEqual(a[1], 20000.0)
            self.assertEqual((a[8], a[9]), (1, 1))
        self.assertEqual(peer.asked_after, [])  # not once the state streams
        with open(os.path.join(out, "fly.json")) as fh:
            self.assertEqual(json.load(fh)["stream_requests"], len(asks))

    def test_it_listens_for_an_autopilot_that_is_the_udp_client(self):
        # issue 16: ArduPilot SITL's --serialN udpclient:HOST:PORT sends to an address, like
        # fly --connect does, so the two could not meet without a relay. fly --listen binds
        # and takes the autopilot from its first datagram: a vehicle that sends first (GUIDED,
        # state for 3 s) is flown, and fly stops when the state ends
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        out = os.path.join(self.tmp, "listen")
        p = subprocess.Popen([SLUNG, "fly", scenario, "--listen", f"udp:127.0.0.1:{port}", "--out", out,
                              "--link-timeout", "0.5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.procs.append(p)
        time.sleep(0.5)  # fly binds
        peer = mavpeer.Peer(port, bind=False)
        peer.play(3.0, mavpeer.hover, custom_mode=4)
        stdout, stderr = p.communicate(timeout=30)
        peer.close()
        self.assertEqual(p.returncode, 4, stdout + stderr)
        with open(os.path.join(out, "fly.json")) as fh:
            fly = json.load(fh)
        self.assertEqual(fly["stop_reason"], "link lost (no state)")
        self.assertGreater(fly["setpoints_sent"], 50)
        self.assertTrue(any(m == 82 for m, _, _, _ in peer.received))  # set-points reached it

    def fly_load_ramp(self, name, tick, send, finish=None):
        """fly against a scripted autopilot that, every `tick` [s] for 3 s, sends a heartbeat
        and send(peer, elapsed), then finish(peer); returns the process, fly.json and the
        logged dphi_L rates over 1-2.5 s (after the rate filter has forgotten its start at
        rate 0: cutoff 3 Hz, time constant 53 ms; before the script stops)"""
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        peer = mavpeer.Peer(port)

        def script():
            peer.wait_for_fly()
            t0 = time.monotonic()
            while time.monotonic() - t0 < 3.0:
                peer.heartbeat(4)
                send(peer, time.monotonic() - t0)
                time.sleep(tick)
            if finish:
                finish(peer)

        r, out = self.fly_scripted(scenario, port, peer, script, name)
        self.assertEqual(r.returncode, 4, r.stdout + r.stderr)  # the script ends: link lost
        with open(os.path.join(out, "fly.json")) as fh:
            fly = json.load(fh)
        with open(os.path.join(out, "log.csv")) as fh:
            rows = list(csv.DictReader(fh))
        rates = [float(row["dphi_L_radps"]) for row in rows if 1.0 <= float(row["t_s"]) <= 2.5]
        self.assertGreater(len(rates), 50)
        return r, fly, rates

    def test_load_rates_follow_the_vehicles_stamps_not_the_arrival(self):
        # the load angle ramps at 0.1 rad/s, sent in bursts: every 40 ms two samples stamped
        # 20 ms apart (the vehicle's clock reading 1 s at the start), so a 50 Hz step finds
        # none or two. The rates come from the stamps, so they are the ramp's slope at every
        # step (differencing on the flight clock gave 0 and 0.2 rad/s in turn); float32
        # angles over 40 ms: 1e-7 rad / 0.02 s = 5e-6 rad/s, the bound 1e-4. Then one sample
        # stamped in the past: refused and counted
        slope = 0.1

        def send(peer, elapsed):
            for stamp in (1.0 + elapsed - 0.02, 1.0 + elapsed):
                peer.state(stamp, angles=(slope * stamp, 0.0), stamp=stamp)

        _, fly, rates = self.fly_load_ramp("stamps", 0.04, send,
                                           lambda peer: peer.state(0.5, stamp=0.5))  # 3.5 s back
        self.assertGreaterEqual(fly["rejected_samples"]["load_angles"], 1)
        for rate in rates:
            self.assertAlmostEqual(rate, slope, delta=1e-4)

    def test_a_source_that_does_not_stamp_still_flies(self):
        # load angles with time_usec 0 throughout (an encoder reader that leaves it unset),
        # ramping at 0.1 rad/s, 50 Hz: taken (not dropped as duplicates), the rates over
        # arrival times. The flight runs until the script stops (3 s); the rates follow the
        # slope on average within 10 % (arrival jitter of a Python sender)
        slope = 0.1
        _, fly, rates = self.fly_load_ramp(
            "unstamped", 0.02, lambda peer, e: peer.state(e, angles=(slope * e, 0.0), stamp=0.0))
        self.assertEqual(fly["stop_reason"], "link lost (no state)")
        self.assertGreater(fly["stopped_at_s"], 2.5)
        self.assertEqual(fly["rejected_samples"]["load_angles"], 0)
        self.assertAlmostEqual(sum(rates) / len(rates), slope, delta=0.1 * slope)

    def test_refuses_to_start(self):
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        self.sitl(scenario, port, "--mode-number", "5")  # e.g. LOITER, not GUIDED
        r = self.fly(scenario, port, os.path.join(self.tmp, "mode"), "--start-timeout", "1")
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        self.assertIn("custom mode 5, not the guided mode 4", r.stdout)
        r = self.fly(scenario, free_port(), os.path.join(self.tmp, "none"), "--start-timeout", "0.5")
        self.assertEqual(r.returncode, 3)
        self.assertIn("no heartbeat", r.stdout)

    def test_px4_offboard(self):
        # PX4: fly streams hold set-points until the vehicle reports OFFBOARD, then flies;
        # against an ArduPilot-like vehicle a PX4 fly refuses (no OFFBOARD)
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        port = free_port()
        self.sitl(scenario, port, "--set", "flight.autopilot=px4")
        r = self.fly(scenario, port, os.path.join(self.tmp, "px4"), "--set", "flight.autopilot=px4")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        summary = json.load(open(os.path.join(self.tmp, "px4", "summary.json")))
        self.assertLess(summary["final_position_error_m"], 0.05)
        port = free_port()
        self.sitl(scenario, port)
        r = self.fly(scenario, port, os.path.join(self.tmp, "mixed"), "--set", "flight.autopilot=px4",
                     "--start-timeout", "1")
        self.assertEqual(r.returncode, 3)
        self.assertIn("not OFFBOARD", r.stdout)

    def test_the_loop_does_not_allocate(self):
        # under valgrind, real time: a 1 s and a 3 s flight make the same number of heap
        # allocations (all in set-up), so the 50 Hz loop allocates nothing; and no memory errors.
        # Within 2: the outputs written after the loop (fly.json's jitter and timing numbers)
        # differ in their digits from run to run, and a string's growth may take one more
        # allocation (seen: 5543 against 5544); a loop that allocated would add at least one
        # per step, 100 more in the longer flight
        import re
        import shutil
        valgrind = shutil.which("valgrind")
        self.assertIsNotNone(valgrind)
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        counts = []
        for duration in ("1", "3"):
            port = free_port()
            p = subprocess.Popen([SLUNG, "sitl", scenario, "--listen", f"udp:127.0.0.1:{port}", "--duration", "10"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            self.procs.append(p)
            p.stdout.readline()
            r = subprocess.run([valgrind, "--error-exitcode=9", SLUNG, "fly", scenario, "--connect",
                                f"udp:127.0.0.1:{port}", "--duration", duration, "--out",
                                os.path.join(self.tmp, "vg" + duration)], capture_output=True, text=True, timeout=300)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            counts.append(int(re.search(r"total heap usage: ([\d,]+) allocs", r.stderr).group(1).replace(",", "")))
        self.assertLessEqual(abs(counts[0] - counts[1]), 2, counts)

    def test_bad_addresses(self):
        scenario = os.path.join(ROOT, "scenarios", "step.yaml")
        for address, fragment in (("serial:/dev/ttyUSB0", "expected udp:HOST:PORT or tcp:HOST:PORT"),
                                  ("udp:127.0.0.1:99999", "the port must be in [1, 65535]"),
                                  ("udp:localhost:14550", "is not an IPv4 address"),
                                  ("udp:10.0.0.5:14550", "not a loopback address")):
            r = subprocess.run([SLUNG, "fly", scenario, "--connect", address, "--out", os.path.join(self.tmp, "bad")],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 2, address)
            self.assertIn(fragment, r.stderr, address)
        # a malformed scenario is rejected the same way as by slung run
        r = subprocess.run([SLUNG, "fly", scenario, "--set", "flight.autopilot=inav", "--connect", "udp:127.0.0.1:14550",
                            "--out", os.path.join(self.tmp, "bad")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("flight.autopilot = inav", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
