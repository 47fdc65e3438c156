#!/usr/bin/python3
"""The 3D replay page of `slung plot` (issue #14) in headless Chromium (Debian's, driven by
playwright-core from npm): it loads offline with no console error, draws each run's load
where its log.csv says, and a screenshot shows the load at the pixel that the log's own
position projects to through the page's camera. Needs SLUNG_CLI and WEB_DIR (tools/web with
its node_modules: `make deps`)."""
import csv
import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np
from scipy.spatial.transform import Rotation
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
WEB_DIR = os.environ.get("WEB_DIR", os.path.join(ROOT, "tools", "web"))
CHECK = os.path.join(HERE, "replay_check.cjs")
FIG8 = os.path.join(ROOT, "scenarios", "figure8_flight.yaml")
MODES = ["none", "zv+df+sigmoid"]
TIMES = [0.0, 12.34, 33.3]


def read_log(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def load_ned(log, i, length):
    p = np.array([log["p_n_m"][i], log["p_e_m"][i], log["p_d_m"][i]])
    phi, theta = log["phi_L_rad"][i], log["theta_L_rad"][i]
    n = np.array([math.sin(theta), -math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)])
    return p + length * n


class Replay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        assert os.path.isdir(os.path.join(WEB_DIR, "node_modules", "playwright-core")), \
            "playwright-core and three are missing: run `make deps` (npm ci in tools/web)"
        cls.tmp = tempfile.mkdtemp(prefix="slung_replay_test_")
        out = os.path.join(cls.tmp, "cmp")
        r = subprocess.run([SLUNG, "compare", FIG8, "--modes", ",".join(MODES), "--set", "simulation.duration=40",
                            "--out", out], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        r = subprocess.run([SLUNG, "plot", out], capture_output=True, text=True, env=dict(os.environ, MPLBACKEND="Agg"))
        assert r.returncode == 0, r.stderr
        cls.plot_stderr = r.stderr
        cls.out = out
        cls.page = os.path.join(out, "figures", "replay.html")
        shots = os.path.join(cls.tmp, "shots")
        os.makedirs(shots)
        r = subprocess.run(["node", CHECK, WEB_DIR, cls.page, shots, *map(str, TIMES)], capture_output=True,
                           text=True, timeout=240)
        assert r.returncode == 0, r.stderr
        cls.result = json.loads(r.stdout)
        cls.logs = [read_log(os.path.join(out, m, "log.csv")) for m in MODES]
        with open(os.path.join(out, MODES[0], "scenario.yaml")) as fh:
            cls.length = yaml.safe_load(fh)["load"]["length"]

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_the_page_loads_offline_with_no_console_error(self):
        self.assertEqual(self.result["errors"], [])
        self.assertEqual(self.result["requests"], [])  # nothing fetched from a network
        self.assertEqual(self.result["runs"], MODES)
        self.assertAlmostEqual(self.result["duration"], 40.0, places=6)
        self.assertGreater(self.result["playedTo"], 0.1)  # play advanced the clock
        with open(os.path.join(self.out, "index.html")) as fh:
            self.assertIn('href="./figures/replay.html"', fh.read())
        self.assertNotIn("warning", self.plot_stderr)

    def test_each_viewport_draws_its_load_where_its_log_says(self):
        dt = self.logs[0]["t_s"][1] - self.logs[0]["t_s"][0]
        stride = max(1, round(0.02 / dt))
        for shot in self.result["shots"]:
            self.assertIn(f"t = {shot['t']:.2f} s", shot["clock"])
            for i, view in enumerate(shot["views"]):
                k = view["frame"]
                self.assertEqual(k, math.floor(shot["t"] / (dt * stride) + 1e-9))
                row = k * stride
                # read back from the drawn objects: the page rounds to 0.1 mm (4 decimals) and
                # three.js holds float32 (1e-6 relative: 3e-5 m at 30 m)
                np.testing.assert_allclose(view["load"], load_ned(self.logs[i], row, self.length), atol=1e-4)
                np.testing.assert_allclose(view["uav"], [self.logs[i][c][row] for c in ("p_n_m", "p_e_m", "p_d_m")],
                                           atol=1e-4)
                # the airframe's axes as drawn = the columns of R(yaw, pitch, roll) from the log
                # (Z-Y-X, body FRD to NED; scipy's own composition), to float32 and 5 decimals
                rpy = [self.logs[i][c][row] for c in ("roll_rad", "pitch_rad", "yaw_rad")]
                R = Rotation.from_euler("ZYX", rpy[::-1]).as_matrix()
                np.testing.assert_allclose(np.array(view["axes"]).T, R, atol=1e-4)
        # the damping modes really differ at 33.3 s (side by side, not one run twice)
        last = self.result["shots"][-1]["views"]
        self.assertGreater(np.linalg.norm(np.subtract(last[0]["load"], last[1]["load"])), 0.05)

    def test_the_screenshot_shows_the_load_where_the_log_projects(self):
        import matplotlib.image as mpimg
        dt = self.logs[0]["t_s"][1] - self.logs[0]["t_s"][0]
        stride = max(1, round(0.02 / dt))
        for shot in self.result["shots"]:
            img = mpimg.imread(shot["file"])[:, :, :3]
            # the load's colour, #ff8800, and nothing else's (antialiased edges excluded)
            mask = (img[:, :, 0] > 0.93) & (np.abs(img[:, :, 1] - 0x88 / 255) < 0.06) & (img[:, :, 2] < 0.08)
            for i, view in enumerate(shot["views"]):
                n, e, d = load_ned(self.logs[i], view["frame"] * stride, self.length)
                # NED -> three.js (x east, y up, z south), then the page's camera
                m = np.array(view["viewProjection"]).reshape(4, 4).T  # three.js stores columns
                clip = m @ np.array([e, -d, -n, 1.0])
                ndc = clip[:3] / clip[3]
                vp = view["viewport"]
                px = vp["x"] + (ndc[0] + 1) / 2 * vp["width"]
                py = vp["y"] + (1 - ndc[1]) / 2 * vp["height"]
                x0, y0 = vp["x"], vp["y"]
                sub = mask[y0:y0 + vp["height"], x0:x0 + vp["width"]]
                ys, xs = np.nonzero(sub)
                self.assertGreater(len(xs), 10, f"no load pixels in view {i} at t = {shot['t']}")
                cx, cy = xs.mean() + x0 + 0.5, ys.mean() + y0 + 0.5
                # a 0.25 m sphere is several pixels wide; its centroid falls within 2 px of
                # the projected centre (perspective shifts it by far less than that here)
                self.assertLess(math.hypot(cx - px, cy - py), 2.0, (shot["t"], i, cx, cy, px, py))

    def test_without_three_js_there_is_no_page_and_plot_says_so(self):
        out = os.path.join(self.tmp, "single")
        r = subprocess.run([SLUNG, "run", os.path.join(ROOT, "scenarios", "step.yaml"), "--set",
                            "simulation.duration=5", "--out", out], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        env = dict(os.environ, MPLBACKEND="Agg", SLUNG_THREE_JS=os.path.join(self.tmp, "absent.js"))
        r = subprocess.run([SLUNG, "plot", out], capture_output=True, text=True, env=env)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("no 3D replay", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "figures", "replay.html")))


if __name__ == "__main__":
    unittest.main()
