#!/usr/bin/python3
"""The flight-log readers at their limits: a 2 GB sparse file behind each format's first bytes
(DataFlash, tlog, ULog, MCAP), and one of nothing but holes. `slung estimate` must give a clear
error (exit 2, one line naming the file) or a result, within the test's time, and its memory
must not follow the file: the readers map the file and keep only what they decode, so the
peak of its anonymous memory (what it allocates; the mapped file's pages are the kernel's
reclaimable cache) stays far under the file's size. The files are sparse (truncate): they take
no disk."""

import os
import subprocess
import tempfile
import time
import unittest

CLI = os.environ.get("SLUNG_CLI", "slung")
SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIO = os.path.join(SRC, "scenarios", "sitl_payload_step.yaml")
SIZE = 2 << 30  # 2 GiB


def read(path, mode="rb"):
    with open(path, mode) as f:
        return f.read()


def sparse(path, head):
    with open(path, "wb") as f:
        f.write(head)
        f.truncate(SIZE)


def anon_kb(pid):
    """the process's anonymous resident memory [kB] (RssAnon: what it allocated, not the
    pages of the files it maps, which are the kernel's cache and reclaimable)"""
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("RssAnon:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def estimate(path):
    """exit code, stderr, peak anonymous memory [MB] (sampled every 10 ms) and wall time [s]
    of slung estimate on path"""
    out = tempfile.mkdtemp()
    t0 = time.monotonic()
    with tempfile.TemporaryFile("w+") as err:
        p = subprocess.Popen([CLI, "estimate", path, "--scenario", SCENARIO, "--set", "estimator.type=imu",
                              "--out", out], stdout=subprocess.DEVNULL, stderr=err, text=True)
        peak = 0
        while p.poll() is None:
            peak = max(peak, anon_kb(p.pid))
            time.sleep(0.01)
            if time.monotonic() - t0 > 240:
                p.kill()
        err.seek(0)
        text = err.read()
    return p.returncode, text, peak / 1024.0, time.monotonic() - t0


class TwoGigabyteSparseFiles(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()

    def tearDown(self):
        for name in os.listdir(self.dir):
            os.remove(os.path.join(self.dir, name))

    def check(self, name, head):
        path = os.path.join(self.dir, name)
        sparse(path, head)
        code, err, anon, wall = estimate(path)
        print("%s: exit %d in %.1f s, peak anonymous memory %.0f MB: %s" %
              (name, code, wall, anon, err.strip()[:160]))
        self.assertEqual(code, 2, err)
        self.assertIn(name, err)
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        # what the reader holds is bounded by what it decodes (nothing, here), not by the file
        # (measured: 2 to 3 MB for each of these)
        self.assertLess(anon, 100.0)

    def test_holes_only(self):
        self.check("holes.bin", b"")

    def test_a_dataflash_header_then_holes(self):
        # the first bytes of the real log (its FMT of FMT), then zeros
        self.check("dataflash.bin", read(os.path.join(SRC, "tests", "data", "arducopter_payload_step.bin"))[:89])

    def test_a_tlog_record_then_holes(self):
        self.check("telemetry.tlog", read(os.path.join(SRC, "tests", "data", "arducopter_payload_step.tlog"))[:29])

    def test_a_ulog_header_then_holes(self):
        self.check("px4.ulg", b"ULog\x01\x12\x35\x01" + bytes(8))

    def test_an_mcap_magic_then_holes(self):
        self.check("bag.mcap", b"\x89MCAP0\r\n")


if __name__ == "__main__":
    unittest.main()
