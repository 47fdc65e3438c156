#!/usr/bin/python3
"""`slung physics` end to end over UDP on 127.0.0.1 (issue 16): a peer that speaks ArduPilot
SITL's JSON interface as SIM_JSON does (servo packets out, one JSON state per line back, in
lockstep) drives slung's vehicle. Without ArduPilot: the real ArduCopter is a manual check
(docs/flight.md). Needs SLUNG_CLI."""
import json
import os
import socket
import struct
import subprocess
import sys
import tempfile
import unittest
import csv

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from netutil import free_port  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
RATE = 1000  # Hz: SIM_RATE_HZ


def servo_packet(frame, pwm, magic=18458, rate=RATE):
    n = 16 if magic == 18458 else 32
    pwm = list(pwm) + [0] * (n - len(pwm))
    return struct.pack("<HHI%dH" % n, magic, rate, frame, *pwm)


class Physics(unittest.TestCase):
    def setUp(self):
        self.port = free_port()
        self.tmp = tempfile.mkdtemp(prefix="slung_physics_test_")
        self.proc = subprocess.Popen([SLUNG, "physics", os.path.join(ROOT, "scenarios", "step.yaml"),
                                      "--listen", f"udp:127.0.0.1:{self.port}", "--idle-timeout", "2",
                                      "--out", self.tmp],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertIn("physics:", self.proc.stdout.readline())
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(2.0)

    def tearDown(self):
        self.sock.close()
        self.proc.kill()
        self.proc.wait()

    def step(self, frame, pwm, **kw):
        self.sock.sendto(servo_packet(frame, pwm, **kw), ("127.0.0.1", self.port))
        data, _ = self.sock.recvfrom(4096)
        text = data.decode()
        self.assertTrue(text.startswith("\n") and text.endswith("\n"), text)
        return json.loads(text)

    def test_lockstep_lift_off_and_hover(self):
        # the hover PWM for 2.75 kg on four 15 N motors, expo 0.65: u = 0.6054 (rotor_pwm)
        weight = 2.75 * 9.81 / 4 / 15.0
        u = (-0.35 + (0.35 ** 2 + 4 * 0.65 * weight) ** 0.5) / (2 * 0.65)
        hover = 1000 + 1000 * u
        s = self.step(0, [1000] * 4)
        self.assertAlmostEqual(s["timestamp"], 1.0 / RATE, places=9)
        self.assertEqual(s["position"], [0, 0, -10])  # on its support at the initial position
        self.assertAlmostEqual(s["imu"]["accel_body"][2], -9.81, places=9)
        self.assertAlmostEqual(s["quaternion"][0], 1.0, places=12)
        # SITL's resend of the same frame is answered with the same state
        again = self.step(0, [1000] * 4)
        self.assertEqual(again, s)
        # 5 % above the hover thrust for 1 s: it lifts off and climbs, level (equal motors: no
        # torque; step.yaml's wind force only pushes it sideways)
        for k in range(1, 1001):
            s = self.step(k, [round(1000 + 1000 * ((-0.35 + (0.35 ** 2 + 4 * 0.65 * 1.05 * weight) ** 0.5) / 1.3))] * 4)
        self.assertAlmostEqual(s["timestamp"], 1001.0 / RATE, places=9)
        self.assertLess(s["position"][2], -10.05)
        self.assertLess(s["velocity"][2], -0.1)
        self.assertAlmostEqual(s["quaternion"][0], 1.0, places=9)
        # then at the hover PWM (rounded to 1 us) the climb rate holds within 3 cm/s over 2 s
        # (1 us of PWM is 0.18 % of the thrust: 0.018 m/s^2)
        for k in range(1001, 1201):
            s = self.step(k, [round(hover)] * 4)
        vz = s["velocity"][2]
        for k in range(1201, 3201):
            s = self.step(k, [round(hover)] * 4)
        self.assertLess(abs(s["velocity"][2] - vz), 0.04)
        # a restart of SITL (its frame counter back at 0): the physics restarts too
        s = self.step(0, [1000] * 4)
        self.assertAlmostEqual(s["timestamp"], 1.0 / RATE, places=9)
        self.assertEqual(s["position"], [0, 0, -10])

    def test_what_is_not_a_servo_packet_is_refused_and_it_ends_when_idle(self):
        self.sock.sendto(b"hello", ("127.0.0.1", self.port))
        self.sock.sendto(servo_packet(0, [1500] * 4, rate=0), ("127.0.0.1", self.port))
        bad = servo_packet(0, [1500] * 4)[:-2]  # a byte pair short
        self.sock.sendto(bad, ("127.0.0.1", self.port))
        with self.assertRaises(socket.timeout):
            self.sock.settimeout(0.5)
            self.sock.recvfrom(4096)
        s = self.step(0, [1000] * 4, magic=29569)  # 32 channels
        self.assertIn("timestamp", s)
        out, _ = self.proc.communicate(timeout=10)  # ends 2 s after the last packet
        self.assertEqual(self.proc.returncode, 0)
        self.assertIn("3 datagrams refused", out)
        self.assertIn("1 frames", out)
        # the truth at 50 Hz: one frame of 1 ms is the row at t = 0.001 s, on the support
        with open(os.path.join(self.tmp, "physics.csv")) as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual(len(rows), 1)
        self.assertAlmostEqual(float(rows[0]["t_s"]), 0.001)
        self.assertEqual(rows[0]["on_support"], "1")
        self.assertAlmostEqual(float(rows[0]["p_d_m"]), -10.0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
