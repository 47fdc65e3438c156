#!/usr/bin/python3
"""ROS 2 bags (MCAP, CDR) and slung's log.mcap read by `slung estimate`: (a) every value
slung's MCAP reader and CDR decoder take out of a bag equals what the official MCAP library
(@mcap/core) and Foxglove's CDR reader (@foxglove/cdr) take out of it; (b) the swing estimator
over a motion-capture bag (pose only: the pseudo-IMU) and pose+IMU bags (zstd chunks, lz4
chunks, big-endian unchunked) against the payload's truth; (c) over slung's own log.mcap;
(d) hostile copies: exit 2 with one line naming the file, or a result.
Needs SLUNG_CLI, ROS2_BAG_DUMP (tests/validation/ros2_bag_dump.cpp), WEB_DIR (tools/web)."""
import json
import os
import random
import shutil
import subprocess
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
DUMP = os.environ.get("ROS2_BAG_DUMP", os.path.join(ROOT, "build", "tests", "ros2_bag_dump"))
WEB_DIR = os.environ.get("WEB_DIR", os.path.join(ROOT, "tools", "web"))
READER = os.path.join(HERE, "ros2_bag_reader.cjs")
WRITER = os.path.join(ROOT, "tools", "ros2_bag_write.py")
SCENARIO = os.path.join(ROOT, "scenarios", "step_flight.yaml")
PY = "/usr/bin/python3"


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)


class Ros2Bag(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="slung_ros2_bag_test_")
        cls.run_dir = os.path.join(cls.tmp, "run")
        r = run([SLUNG, "run", SCENARIO, "--format", "csv,mcap", "--out", cls.run_dir])
        assert r.returncode == 0, r.stdout + r.stderr
        cls.bags = {}
        # the defaults: 0.5 ms stamp jitter, 0.2 mm position noise, 2 % dropped frames
        for key, extra in {"pose": [], "pose_steady": ["--jitter", "0"], "imu": ["--imu", "--zstd"],
                           "lz4": ["--imu", "--lz4", "--chunk", "20000"],
                           "big": ["--imu", "--big-endian", "--unchunked", "--seed", "2"]}.items():
            path = os.path.join(cls.tmp, key + ".mcap")
            w = run([PY, WRITER, cls.run_dir, path] + extra)
            assert w.returncode == 0, w.stderr
            cls.bags[key] = path

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def estimate(self, log, name):
        out = os.path.join(self.tmp, "est_" + name)
        r = run([SLUNG, "estimate", log, "--scenario", SCENARIO, "--out", out])
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(out, "estimate.json")) as fh:
            return json.load(fh)

    def test_every_value_equals_mcap_core_and_foxglove_cdr(self):
        if not os.path.isdir(os.path.join(WEB_DIR, "node_modules", "@foxglove", "cdr")):
            self.skipTest("@foxglove/cdr is missing: make deps")
        total = 0
        for key, path in self.bags.items():
            ours = run([DUMP, path])
            self.assertEqual(ours.returncode, 0, ours.stderr)
            theirs = run(["node", READER, WEB_DIR, path])
            self.assertEqual(theirs.returncode, 0, theirs.stderr)
            a = [json.loads(x) for x in ours.stdout.splitlines()]
            b = [json.loads(x) for x in theirs.stdout.splitlines()]
            self.assertEqual(len(a), len(b), key)
            self.assertGreater(len(a), 1000, key)
            for x, y in zip(a, b):
                self.assertEqual(x, y, key)  # exact: every double bit for bit (17 digits)
                total += sum(isinstance(v, float) for v in x)
            if not key.startswith("pose"):
                self.assertIn("/imu", {x[0] for x in a})
        print(f"\n{total} decoded doubles equal to @mcap/core + @foxglove/cdr")
        self.assertGreater(total, 50000)

    def test_pose_only_bag_motion_capture(self):
        # the pseudo-IMU differentiates the position twice: a stamp off by dt at speed v is a
        # position off by v dt, so the stamps' jitter, not the position noise or the dropped
        # frames, sets the error (measured: 0.36 deg theta rms without any, 0.41 with the 0.2 mm
        # noise, 0.37 with the drops, 1.86 with the 0.5 ms jitter)
        for key, bound in (("pose_steady", 1.0), ("pose", 3.0)):
            j = self.estimate(self.bags[key], key)
            self.assertEqual(j["format"], "MCAP (ROS 2 bag)")
            self.assertTrue(any("pseudo-IMU" in n for n in j["notes"]), j["notes"])
            t = j["truth"]
            print(f"\n{key}: phi rms {t['phi_rms_deg']:.3f} deg, theta rms {t['theta_rms_deg']:.3f} deg, "
                  f"{t['samples']} samples")
            self.assertGreater(t["samples"], 500)
            self.assertLess(t["phi_rms_deg"], bound)
            self.assertLess(t["theta_rms_deg"], bound)

    def test_pose_and_imu_bag_zstd(self):
        for key in ("imu", "lz4", "big"):
            j = self.estimate(self.bags[key], key)
            self.assertTrue(any("IMU /imu" in n for n in j["notes"]), j["notes"])
            t = j["truth"]
            print(f"\n{key}: phi rms {t['phi_rms_deg']:.3f} deg, theta rms {t['theta_rms_deg']:.3f} deg, "
                  f"{t['samples']} samples")
            self.assertGreater(t["samples"], 500)
            self.assertLess(t["phi_rms_deg"], 1.0)
            self.assertLess(t["theta_rms_deg"], 1.0)

    def test_slung_own_log_mcap(self):
        j = self.estimate(os.path.join(self.run_dir, "log.mcap"), "own")
        self.assertEqual(j["format"], "MCAP (slung's log.mcap)")
        t = j["truth"]
        print(f"\nlog.mcap: phi rms {t['phi_rms_deg']:.3f} deg, theta rms {t['theta_rms_deg']:.3f} deg")
        self.assertGreater(t["samples"], 500)
        self.assertLess(t["phi_rms_deg"], 1.0)
        self.assertLess(t["theta_rms_deg"], 1.0)

    def test_hostile_copies_exit_2_with_one_line_or_a_result(self):
        rng = random.Random(7)
        with open(self.bags["imu"], "rb") as fh:
            data = fh.read()
        copies = []
        for n in (1, 5, 8, 9, 30, len(data) // 3, len(data) - 30, len(data) - 1):
            copies.append(data[:n])
        for _ in range(12):
            b = bytearray(data)
            for _ in range(rng.randint(1, 4)):
                b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
            copies.append(bytes(b))
        b = bytearray(data)
        b[9 + 8:9 + 16] = (2**63).to_bytes(8, "little")  # the Header's length lies
        copies.append(bytes(b))
        refused = 0
        for i, c in enumerate(copies):
            path = os.path.join(self.tmp, f"hostile_{i}.mcap")
            with open(path, "wb") as fh:
                fh.write(c)
            out = os.path.join(self.tmp, f"hostile_out_{i}")
            r = run([SLUNG, "estimate", path, "--scenario", SCENARIO, "--out", out])
            self.assertIn(r.returncode, (0, 2), f"copy {i}: {r.stdout}{r.stderr}")
            if r.returncode == 2:
                refused += 1
                lines = r.stderr.strip().splitlines()
                self.assertEqual(len(lines), 1, f"copy {i}: {r.stderr}")
                self.assertIn(path, lines[0])
            else:
                self.assertTrue(os.path.exists(os.path.join(out, "estimate.json")))
        print(f"\n{len(copies)} hostile copies: {refused} refused (exit 2, one line), the rest read")
        self.assertGreater(refused, 3)


if __name__ == "__main__":
    unittest.main()
