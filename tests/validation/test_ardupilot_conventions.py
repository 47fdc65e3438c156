#!/usr/bin/python3
"""`slung fly` with ArduPilot's conventions (issue 16), against a scripted autopilot on a
TCP port of 127.0.0.1 (mavpeer.TcpPeer, as ArduPilot SITL's serial ports): the parameters it
reads and the ones it refuses, the SITL take-off, the start where the vehicle is, the hold
it sends when it hands the vehicle back (and the stops after which it sends none), and load
angles from a payload's own GNSS fix. The real ArduCopter is test_arducopter.py's. Needs
SLUNG_CLI."""
import csv
import json
import math
import os
import re
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mavpeer  # noqa: E402
from netutil import free_tcp_port  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
STEP = os.path.join(ROOT, "scenarios", "step.yaml")
GOOD = {"MOT_THST_HOVER": 0.45, "GUID_OPTIONS": 8, "ATC_ANGLE_BOOST": 0, "GUID_TIMEOUT": 3}
HOME = (-35.3632621, 149.1652374, 584.0)  # lat, lon [deg], alt [m]
R = 6378137.0


def fix(ned, t_ms, v=(0.0, 0.0, 0.0)):
    """GLOBAL_POSITION_INT fields of a NED position [m] from HOME (flat earth)."""
    lat = HOME[0] + math.degrees(ned[0] / R)
    lon = HOME[1] + math.degrees(ned[1] / (R * math.cos(math.radians(HOME[0]))))
    alt = HOME[2] - ned[2]
    return (int(t_ms), int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)),
            int(round(-ned[2] * 1000)), int(v[0] * 100), int(v[1] * 100), int(v[2] * 100), 0)


class Vehicle:
    """A scripted ArduCopter: GUIDED (or switched to it by DO_SET_MODE), armed by
    COMPONENT_ARM_DISARM, climbing at 1 m/s after NAV_TAKEOFF; its state at 50 Hz."""

    def __init__(self, peer, p=(0.0, 0.0, -10.0), yaw=0.0, mode=4, armed=True, load=True, payload=None,
                 vehicle_fix=True, throttle=None, payload_every=5, fix_always=False, terrain=None,
                 clock=1.0):
        self.peer, self.p, self.yaw, self.mode, self.armed = peer, list(p), yaw, mode, armed
        self.payload_every = payload_every  # the payload's fix every this many 50 Hz ticks
        self.fix_always = fix_always  # the vehicle's GLOBAL_POSITION_INT without a payload too
        self.clock = clock  # its stamps run this many times faster than the wall (fly --speedup)
        self.terrain = terrain  # (mask, lat, lon, spacing, requests per tick): TERRAIN_REQUEST at 5 Hz
        self.load, self.payload, self.vehicle_fix, self.throttle = load, payload, vehicle_fix, throttle
        self.target_z = None
        self.script = []  # (t, callable(vehicle))
        self.seen = 0

    def commands(self):
        for m, _, _, payload in self.peer.received[self.seen:]:
            if m == 76:
                f = struct.unpack("<7fHBBB", bytes(payload).ljust(33, b"\0")[:33])
                cmd = f[7]
                if cmd == 176:
                    self.mode = int(f[1])
                elif cmd == 400:
                    self.armed = f[0] == 1.0
                elif cmd == 22 and self.armed:
                    self.target_z = self.p[2] - f[6]
                self.peer.send(77, cmd, 0)
        self.seen = len(self.peer.received)

    def run(self, seconds):
        t0 = time.monotonic()
        k = 0
        while time.monotonic() - t0 < seconds:
            t = time.monotonic() - t0
            while self.script and t >= self.script[0][0]:
                self.script.pop(0)[1](self)
            self.commands()
            if self.target_z is not None:  # 1 m/s up to the take-off height
                self.p[2] = max(self.target_z, self.p[2] - 0.02)
            if k % 5 == 0:
                self.peer.send(0, self.mode, 2, 3, 0x89 if self.armed else 0x09, 4, 3)
            ms = int(t * 1000 * self.clock) + 1
            vz = -1.0 if self.target_z is not None and self.p[2] > self.target_z else 0.0
            self.peer.send(32, ms, *self.p, 0.0, 0.0, vz)
            self.peer.send(30, ms, 0.0, 0.0, self.yaw, 0.0, 0.0, 0.0)
            if self.load:
                self.peer.send(250, int(t * 1e6 * self.clock) + 1, 0.0, 0.0, 0.0, b"LOAD_ANG\0\0")
            if self.throttle is not None:  # its own throttle, as ATTITUDE_TARGET echoes it
                self.peer.send(83, ms, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, self.throttle, 0x07)
            if self.fix_always and self.payload is None:
                self.peer.send(33, *fix(self.p, ms))
            if self.terrain is not None and k % 10 == 0:
                mask, lat, lon, spacing, n = self.terrain
                for _ in range(n):
                    self.peer.send(133, mask, lat, lon, spacing)
            if self.payload is not None:
                self.peer.sysid, self.peer.compid = 1, 1
                if self.vehicle_fix:
                    self.peer.send(33, *fix(self.p, ms))
                if k % self.payload_every == 0:  # its own fix (10 Hz), as system 2, component 35
                    self.peer.sysid, self.peer.compid = 2, 35
                    self.peer.send(33, *fix([a + b for a, b in zip(self.p, self.payload)], ms))
                    self.peer.sysid, self.peer.compid = 1, 1
            k += 1
            time.sleep(0.02)


class Conventions(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_ardupilot_conv_")

    def fly(self, vehicle_kw, *extra, params=GOOD, seconds=8.0, script=(), scenario=STEP):
        port = free_tcp_port()
        peer = mavpeer.TcpPeer(port, params=params)
        out = os.path.join(self.tmp, "fly%d" % port)
        p = subprocess.Popen([SLUNG, "fly", scenario, "--connect", f"tcp:127.0.0.1:{port}", "--out", out, *extra],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        peer.wait_for_fly()
        v = Vehicle(peer, **vehicle_kw)
        v.script = sorted(script, key=lambda s: s[0])
        runner = threading.Thread(target=v.run, args=(seconds,), daemon=True)
        runner.start()
        text, _ = p.communicate(timeout=120)
        runner.join(timeout=30)
        peer.drain()
        peer.close()
        with open(os.path.join(out, "fly.json")) as fh:
            report = json.load(fh)
        return p.returncode, report, out, peer, text

    def test_it_reads_the_parameters_flies_over_tcp_and_holds_where_it_ended(self):
        rc, report, out, peer, text = self.fly({"p": (3.0, -2.0, -7.0), "yaw": 0.5}, "--read-params", "--start-here",
                                               "--duration", "2")
        self.assertEqual(rc, 0, text)
        self.assertEqual(report["link"], "tcp")
        # the hover thrust flown is the vehicle's MOT_THST_HOVER, not the scenario's 0.5
        self.assertEqual(report["vehicle_params"]["GUID_OPTIONS"], 8)
        self.assertAlmostEqual(report["vehicle_params"]["hover_thrust_flown"], 0.45, places=6)
        # the mission moved onto the vehicle (step.yaml starts at [0, 0, -10]) with its heading
        self.assertEqual([round(x, 3) for x in report["start"]["moved_by_m"]], [3.0, -2.0, 3.0])
        self.assertAlmostEqual(report["start"]["yaw_deg"], math.degrees(0.5), places=3)
        sps = [struct.unpack("<I4f3ffBBB", p.ljust(39, b"\0")[:39]) for p in peer.sent(82)]
        self.assertGreater(len(sps), 50)
        w, x, y, z = sps[0][1:5]
        self.assertAlmostEqual(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)), 0.5, places=3)
        # at the start the controller asks for the weight (and the known wind): near hover
        self.assertAlmostEqual(sps[0][8], 0.45, delta=0.05)
        # slung is 255/191 (a ground station's system; the onboard computer's component)
        ids = {(s, c) for m, s, c, _ in peer.received}
        self.assertEqual(ids, {(255, 191)})
        # completed in the mode with fresh state: a position hold where the vehicle is
        holds = [struct.unpack("<I11fHBBB", p.ljust(53, b"\0")[:53]) for p in peer.sent(84)]
        self.assertGreaterEqual(len(holds), 1)
        self.assertEqual([round(v, 3) for v in holds[-1][1:4]], [3.0, -2.0, -7.0])
        self.assertEqual(holds[-1][12:15], (0x0DF8, 1, 1))
        self.assertEqual(report["on_stop"]["sent"], "position hold (SET_POSITION_TARGET_LOCAL_NED)")
        # the outputs of slung run: the scenario as flown (the vehicle's hover thrust, the
        # moved mission) beside log.csv and summary.json, so that slung plot draws the flight
        with open(os.path.join(out, "scenario.yaml")) as fh:
            flown = fh.read()
        # (PARAM_VALUE is a float32: 0.45 reads 0.449999988)
        self.assertAlmostEqual(float(re.search(r"hover_thrust: (\S+)", flown).group(1)), 0.45, places=6)
        # the mission moved with the start: the step kept as a step from the vehicle's position
        self.assertIn("type: step\n  step: [20.0, 0.0, 0.0]", flown)
        self.assertIn("position: [3.0, -2.0, -7.0]", flown)
        with open(os.path.join(out, "summary.json")) as fh:
            self.assertEqual(json.load(fh)["final_waypoint_m"], [23.0, -2.0, -7.0])
        self.assertIn("yaw_deg: 28.64", flown)  # the vehicle's heading, 0.5 rad
        r = subprocess.run([SLUNG, "plot", out, "--out", os.path.join(self.tmp, "plots")], capture_output=True,
                           text=True, timeout=300, env={**os.environ, "MPLBACKEND": "Agg"})
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

    def test_it_refuses_a_climb_rate_thrust_an_angle_boost_and_a_silent_vehicle(self):
        cases = (({**GOOD, "GUID_OPTIONS": 0}, "GUID_OPTIONS = 0 lacks bit 3"),
                 ({**GOOD, "ATC_ANGLE_BOOST": 1}, "ATC_ANGLE_BOOST"),
                 ({**GOOD, "MOT_THST_HOVER": 0.97}, "MOT_THST_HOVER = 0.97"),
                 ({**GOOD, "ATC_ANGLE_BOOST": None}, "did not report ATC_ANGLE_BOOST"),
                 ({"GUID_TIMEOUT": 3}, "did not report MOT_THST_HOVER, GUID_OPTIONS"))
        for params, words in cases:
            params = {k: v for k, v in params.items() if v is not None}
            with self.subTest(words=words):
                rc, report, _, peer, text = self.fly({}, "--read-params", "--start-timeout", "3", params=params,
                                                     seconds=4)
                self.assertEqual(rc, 3, text)
                self.assertIn(words, report["stop_reason"])
                self.assertEqual(peer.sent(82), [])  # not one set-point

    def test_a_mode_change_hands_the_vehicle_to_the_pilot_and_sends_no_hold(self):
        rc, report, _, peer, text = self.fly({}, "--duration", "5", script=[(2.0, lambda v: setattr(v, "mode", 5))])
        self.assertEqual(rc, 4, text)
        self.assertIn("mode change", report["stop_reason"])
        self.assertEqual(peer.sent(84), [])
        self.assertEqual(report["on_stop"]["sent"], "nothing")
        # --no-hold: nothing after a completed flight either
        rc, report, _, peer, text = self.fly({}, "--duration", "1", "--no-hold")
        self.assertEqual(rc, 0, text)
        self.assertEqual(peer.sent(84), [])
        # a lost link: the state stops after 2 s of a 6 s flight; no hold at a stale position
        rc, report, _, peer, text = self.fly({}, "--duration", "6", seconds=2.0)
        self.assertEqual(rc, 4, text)
        self.assertIn("link lost", report["stop_reason"])
        self.assertEqual(peer.sent(84), [])
        self.assertEqual(report["on_stop"]["sent"], "nothing")

    def test_it_takes_off_in_sitl_then_flies_from_where_it_climbed_to(self):
        # disarmed on the ground in another mode: DO_SET_MODE, arm, take off 4 m, settle, then
        # the mission from there
        # (--speedup runs the vehicle's time 5x: the settle's 10 s are 2 s of wall time, about
        # 100 echoes at this vehicle's 50 Hz, twice the 50 fly needs to trust the measurement;
        # the 1 m/s climb here is wall time, 4 s)
        sitl = {**GOOD, "SIM_SPEEDUP": 1}
        rc, report, _, peer, text = self.fly({"p": (1.0, 1.0, 0.0), "mode": 0, "armed": False, "throttle": 0.47,
                                              "clock": 5.0},
                                             "--sitl-takeoff", "4", "--start-here", "--speedup", "5", "--duration",
                                             "10", params=sitl, seconds=30)
        self.assertEqual(rc, 0, text)
        self.assertAlmostEqual(report["takeoff"]["ground_z_m"], 0.0, places=3)
        # the hover thrust flown is the throttle measured in the settle, not MOT_THST_HOVER
        self.assertGreaterEqual(report["takeoff"]["throttle_echoes"], 50)
        self.assertAlmostEqual(report["takeoff"]["hover_throttle_measured"], 0.47, places=5)
        self.assertAlmostEqual(report["takeoff"]["hover_thrust_flown"], 0.47, places=5)
        self.assertAlmostEqual(report["start"]["position_m"][2], -4.0, places=3)
        cmds = [struct.unpack("<7fHBBB", p.ljust(33, b"\0")[:33])[7] for p in peer.sent(76)]
        for cmd in (176, 400, 22):
            self.assertIn(cmd, cmds)
        # not a vehicle that has no SIM_SPEEDUP (a real one behind a router on loopback): no
        # mode change, no arming
        rc, report, _, peer, text = self.fly({"p": (1.0, 1.0, 0.0), "mode": 0, "armed": False}, "--sitl-takeoff", "4",
                                             "--start-timeout", "3", seconds=4)
        self.assertEqual(rc, 3, text)
        self.assertIn("SIM_SPEEDUP", report["stop_reason"])
        cmds = [struct.unpack("<7fHBBB", p.ljust(33, b"\0")[:33])[7] for p in peer.sent(76)]
        self.assertNotIn(176, cmds)
        self.assertNotIn(400, cmds)
        # and not on a link that leaves this machine, nor over a UDP --listen with TCP
        r = subprocess.run([SLUNG, "fly", STEP, "--connect", "udp:10.0.0.5:14550", "--allow-remote",
                            "--sitl-takeoff", "5", "--out", os.path.join(self.tmp, "x")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("loopback", r.stderr)
        r = subprocess.run([SLUNG, "fly", STEP, "--listen", "tcp:127.0.0.1:5760", "--out", os.path.join(self.tmp, "x")],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--listen takes udp", r.stderr)

    def test_nothing_listening_on_tcp_is_a_refusal(self):
        out = os.path.join(self.tmp, "none")
        r = subprocess.run([SLUNG, "fly", STEP, "--connect", f"tcp:127.0.0.1:{free_tcp_port()}", "--start-timeout",
                            "1", "--out", out], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 3, r.stdout + r.stderr)
        with open(os.path.join(out, "fly.json")) as fh:
            self.assertIn("nothing accepted a connection", json.load(fh)["stop_reason"])

    def test_load_angles_from_the_payloads_own_fix(self):
        # the payload 4.2 m from the vehicle at phi_L = 0.1, theta_L = -0.2 rad (eqs. (12)-(13):
        # n = [sin th, -sin ph cos th, cos ph cos th]); no LOAD_ANG at all
        phi, theta = 0.1, -0.2
        n = (math.sin(theta), -math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta))
        rc, report, out, _, text = self.fly({"load": False, "payload": [4.2 * c for c in n]}, "--payload-sysid", "2",
                                            "--duration", "2")
        self.assertEqual(rc, 0, text)
        self.assertGreater(report["payload"]["fixes"], 5)
        self.assertEqual(report["rejected_samples"]["load_angles"], 0)
        self.assertEqual(report["on_stop"]["sent"], "position hold (SET_POSITION_TARGET_LOCAL_NED)")
        with open(os.path.join(out, "log.csv")) as fh:
            rows = list(csv.DictReader(fh))
        # degE7 rounds a fix to 1.1 cm north, 0.9 cm east, and the altitude to 1 mm: over 4.2 m
        # up to 2 x 1.1 / 420 = 5e-3 rad between two fixes
        for r in rows[10:]:
            self.assertAlmostEqual(float(r["phi_L_meas_rad"]), phi, delta=5e-3)
            self.assertAlmostEqual(float(r["theta_L_meas_rad"]), theta, delta=5e-3)


    def test_no_load_angles_without_the_vehicles_fix_or_from_a_fix_off_the_cable(self):
        n = (0.0, 0.0, 1.0)
        # the payload's fix, but none of the vehicle's: nothing to compare it with
        rc, report, _, _, text = self.fly({"load": False, "payload": [4.2 * c for c in n], "vehicle_fix": False},
                                          "--payload-sysid", "2", "--start-timeout", "2", seconds=3)
        self.assertEqual(rc, 3, text)
        self.assertGreater(report["rejected_samples"]["load_angles"], 5)
        # a fix 8 m away on a 4.2 m cable (outside 25 %): a bad fix, not a swing
        rc, report, _, _, text = self.fly({"load": False, "payload": [8.0 * c for c in n]}, "--payload-sysid", "2",
                                          "--start-timeout", "2", seconds=3)
        self.assertEqual(rc, 3, text)
        self.assertGreater(report["rejected_samples"]["load_angles"], 5)

    def test_an_absurd_hover_throttle_is_refused_read_or_measured(self):
        # issue 24: 0.06 or 0.94 of thrust at hover is no vehicle slung can fly: ArduCopter
        # itself constrains MOT_THST_HOVER to [0.125, 0.6875] (AP_MotorsMulticopter.h), and
        # a throttle more than 1.5x off the scenario's hover_thrust (0.5 for step.yaml's
        # 2.75 kg) is another mass or other motors
        cases = (({**GOOD, "MOT_THST_HOVER": 0.06}, "outside [0.125000, 0.687500]"),
                 ({**GOOD, "MOT_THST_HOVER": 0.94}, "outside [0.125000, 0.687500]"),
                 ({**GOOD, "MOT_THST_HOVER": 0.15}, "more than a factor 1.5"))
        for params, words in cases:
            with self.subTest(hover=params["MOT_THST_HOVER"]):
                rc, report, _, peer, text = self.fly({}, "--read-params", "--start-timeout", "3", params=params,
                                                     seconds=4)
                self.assertEqual(rc, 3, text)
                self.assertIn(words, report["stop_reason"])
                self.assertEqual(peer.sent(82), [])
        # the throttle measured in --sitl-takeoff's settle: an echo of 0.06 is not flown
        sitl = {**GOOD, "SIM_SPEEDUP": 1}
        rc, report, _, peer, text = self.fly({"p": (0.0, 0.0, 0.0), "mode": 0, "armed": False, "throttle": 0.06,
                                              "clock": 5.0},
                                             "--sitl-takeoff", "4", "--speedup", "5", "--start-here",
                                             params=sitl, seconds=15)
        self.assertEqual(rc, 3, text)
        self.assertIn("the hover throttle after the take-off", report["stop_reason"])
        self.assertEqual(peer.sent(82), [])

    def test_a_pilot_who_takes_the_vehicle_during_the_take_off_has_it(self):
        # the second review: LOITER during the climb went unnoticed until the hand-over
        sitl = {**GOOD, "SIM_SPEEDUP": 1}
        rc, report, _, peer, text = self.fly({"p": (0.0, 0.0, 0.0), "mode": 0, "armed": False},
                                             "--sitl-takeoff", "4", params=sitl, seconds=8,
                                             script=[(3.0, lambda v: setattr(v, "mode", 5))])
        self.assertEqual(rc, 3, text)
        self.assertIn("left the guided mode during the take-off", report["stop_reason"])
        self.assertLess(report["stopped_at_s"], 5.0)
        self.assertEqual(peer.sent(82), [])
        # and a speed-up of 1e30 is no SITL's
        rc, report, _, peer, text = self.fly({"p": (0.0, 0.0, 0.0), "mode": 0, "armed": False},
                                             "--sitl-takeoff", "4", "--start-timeout", "3",
                                             params={**GOOD, "SIM_SPEEDUP": 1e30}, seconds=4)
        self.assertEqual(rc, 3, text)
        self.assertIn("SIM_SPEEDUP", report["stop_reason"])
        cmds = [struct.unpack("<7fHBBB", p.ljust(33, b"\0")[:33])[7] for p in peer.sent(76)]
        self.assertNotIn(400, cmds)

    def test_load_data_that_stop_before_arming_are_refused_with_nothing_armed(self):
        # issue 33: the start check asks for every stream at its rate over the last second,
        # before arming. The payload's fixes stop 0.5 s after the start: fly never arms
        sitl = {**GOOD, "SIM_SPEEDUP": 1}
        rc, report, _, peer, text = self.fly(
            {"p": (0.0, 0.0, 0.0), "mode": 0, "armed": False, "load": False, "payload": [0.0, 0.0, 4.2]},
            "--sitl-takeoff", "4", "--payload-sysid", "2", "--start-timeout", "4", params=sitl, seconds=6,
            script=[(0.5, lambda v: setattr(v, "payload", None))])
        self.assertEqual(rc, 3, text)
        self.assertIn("load angles stopped arriving", report["stop_reason"])
        self.assertIn("nothing armed", report["stop_reason"])
        cmds = [struct.unpack("<7fHBBB", p.ljust(33, b"\0")[:33])[7] for p in peer.sent(76)]
        self.assertNotIn(400, cmds)  # no COMPONENT_ARM_DISARM
        self.assertEqual(peer.sent(82), [])

    def test_load_data_refused_after_the_take_off_stop_the_hand_over(self):
        # issue 33's newcomer: the payload's fixes were accepted during the climb, then every
        # one refused (off the cable). Before: fly started and stopped at once with "bad data"
        # (exit 4, 0 set-points). Now the hand-over check refuses (exit 3) within 3 s
        sitl = {**GOOD, "SIM_SPEEDUP": 1}
        rc, report, _, peer, text = self.fly(
            # (the fix every tick: at --speedup 5 the vehicle's 50 Hz is 10 Hz of flight time)
            {"p": (0.0, 0.0, 0.0), "mode": 0, "armed": False, "load": False, "payload": [0.0, 0.0, 4.2],
             "throttle": 0.47, "payload_every": 1, "clock": 5.0},
            "--sitl-takeoff", "4", "--payload-sysid", "2", "--speedup", "5", "--start-here", params=sitl,
            seconds=15, script=[(5.5, lambda v: setattr(v, "payload", [0.0, 0.0, 8.0]))])
        self.assertEqual(rc, 3, text)
        self.assertIn("load angles stopped arriving", report["stop_reason"])
        self.assertIn("at the hand-over after the take-off", report["stop_reason"])
        self.assertIn("hover_thrust_flown", report["takeoff"])  # the take-off was done
        self.assertEqual(peer.sent(82), [])  # not one set-point
        self.assertGreater(report["rejected_samples"]["load_angles"], 0)

    def test_flat_terrain_answers_the_vehicles_terrain_requests(self):
        # issue 33: ArduPilot's payload model needs terrain, which a ground station sends
        # (TERRAIN_DATA for each 4x4 block of a TERRAIN_REQUEST's mask); --flat-terrain gives
        # flat ground at the vehicle's home altitude. The frames are checked here with this
        # file's own CRC and field layout (common.xml), not slung's codec
        lat, lon = int(HOME[0] * 1e7), int(HOME[1] * 1e7)
        mask = (1 << 0) | (1 << 5) | (1 << 55)
        rc, report, _, peer, text = self.fly({"fix_always": True, "terrain": (mask, lat, lon, 100, 1)},
                                             "--flat-terrain", "--duration", "2", seconds=3)
        self.assertEqual(rc, 0, text)
        frames = []
        for m, sysid, compid, payload in peer.received:
            if m == 134:
                frames.append(struct.unpack("<iiH16hB", bytes(payload).ljust(43, b"\0")))
        self.assertGreater(len(frames), 10)
        for f in frames:
            self.assertEqual(f[:3], (lat, lon, 100))
            self.assertEqual(set(f[3:19]), {584})  # HOME's 584 m: the fix's alt - relative_alt
            self.assertIn(f[19], (0, 5, 55))
        t = report["terrain"]
        self.assertEqual(t["flat_at_home_altitude_m"], 584)
        self.assertEqual(t["blocks_sent"], 3 * t["answered"])
        self.assertEqual(len(frames), t["blocks_sent"])
        # each frame's CRC-16/MCRF4XX, with TERRAIN_DATA's CRC_EXTRA (229)
        terrain_frames = [f for f in peer.raw if f[7] == 134 and f[8] == 0 and f[9] == 0]
        self.assertEqual(len(terrain_frames), len(frames))
        for f in terrain_frames:
            n = f[1]
            self.assertEqual(mavpeer.crc16(bytes([229]), mavpeer.crc16(f[1:10 + n])),
                             f[10 + n] | (f[11 + n] << 8))
        # a vehicle that floods requests gets at most 10 answers a second
        rc, report, _, peer, text = self.fly({"fix_always": True, "terrain": (mask, lat, lon, 100, 50)},
                                             "--flat-terrain", "--duration", "2", seconds=3)
        self.assertEqual(rc, 0, text)
        self.assertGreater(report["terrain"]["requests"], 200)
        self.assertLessEqual(report["terrain"]["answered"], 10 * 4)  # the start, and 2 s of flight
        # without the option: no answer at all
        rc, report, _, peer, text = self.fly({"fix_always": True, "terrain": (mask, lat, lon, 100, 1)},
                                             "--duration", "1", seconds=2)
        self.assertEqual(rc, 0, text)
        self.assertEqual(peer.sent(134), [])
        self.assertNotIn("terrain", report)
        # and never off this machine
        r = subprocess.run([SLUNG, "fly", STEP, "--connect", "udp:10.0.0.5:14550", "--allow-remote",
                            "--flat-terrain", "--out", os.path.join(self.tmp, "x")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("loopback", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
