#!/usr/bin/python3
"""log.mcap (issue #14): read back by an independent reader, the official MCAP library
(@mcap/core from npm, tools/web), through its index and as a stream, and checked against
log.csv: message counts, CRCs, every sampled value, the frames and the scene.
Needs SLUNG_CLI and WEB_DIR (tools/web with its node_modules: `make deps`)."""
import csv
import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
WEB_DIR = os.environ.get("WEB_DIR", os.path.join(ROOT, "tools", "web"))
READER = os.path.join(HERE, "mcap_reader.cjs")
FIG8 = os.path.join(ROOT, "scenarios", "figure8_flight.yaml")


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return rows


def value(text):
    return None if text in ("", "nan", "-nan") else float(text)


class Mcap(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.assertTrue(cls, os.path.isdir(os.path.join(WEB_DIR, "node_modules", "@mcap", "core")),
                       "@mcap/core is missing: run `make deps` (npm ci in tools/web)")
        cls.tmp = tempfile.mkdtemp(prefix="slung_mcap_test_")
        # a gusty flight on a route: wind arrow, waypoints, attitude all non-trivial; 20 s
        r = subprocess.run([SLUNG, "run", FIG8, "--set", "simulation.duration=20", "--format", "csv,mcap",
                            "--out", cls.tmp], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr
        cls.rows = read_csv(os.path.join(cls.tmp, "log.csv"))
        out = subprocess.run(["node", READER, WEB_DIR, os.path.join(cls.tmp, "log.mcap")], capture_output=True,
                             text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        cls.read = json.loads(out.stdout)
        with open(os.path.join(cls.tmp, "scenario.yaml")) as fh:
            cls.length = yaml.safe_load(fh)["load"]["length"]  # the true cable
        cls.by_time = {round(float(r["t_s"]) * 1e9): r for r in cls.rows}

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_the_index_the_stream_and_the_crcs_agree(self):
        d = self.read
        n = len(self.rows)
        self.assertEqual(d["header"]["library"].split()[0], "slung")
        self.assertEqual({c["topic"]: c["messageEncoding"] for c in d["channels"]},
                         {"/slung/log": "json", "/tf": "json", "/slung/scene": "json"})
        self.assertEqual({s["name"] for s in d["schemas"]},
                         {"slung.LogRow", "foxglove.FrameTransforms", "foxglove.SceneUpdate"})
        self.assertTrue(all(s["encoding"] == "jsonschema" for s in d["schemas"]))
        # one message per log row on each topic, by the summary, the index and the stream
        self.assertEqual(d["indexed"], {"/slung/log": n, "/tf": n, "/slung/scene": n})
        self.assertEqual(d["statistics"]["messageCount"], 3 * n)
        self.assertEqual(sorted(d["statistics"]["channelMessageCounts"].values()), [n, n, n])
        self.assertEqual(d["streamRecords"]["Message"], 3 * n)
        self.assertTrue(d["streamDone"])
        self.assertGreaterEqual(d["chunkIndexes"], 1)
        self.assertEqual(d["chunkIndexes"], d["streamRecords"]["Chunk"] if "Chunk" in d["streamRecords"]
                         else d["statistics"]["chunkCount"])
        self.assertTrue(d["ordered"])
        self.assertTrue(d["dataSectionCrcOk"])

    def test_log_rows_equal_log_csv_bit_for_bit(self):
        self.assertGreater(len(self.read["rows"]), 5)
        for sample in self.read["rows"]:
            csv_row = self.by_time[sample["logTime"]]  # log time = t_k in ns
            self.assertEqual(set(sample["row"]), set(csv_row))
            for name, text in csv_row.items():
                self.assertEqual(sample["row"][name], value(text), name)

    def test_frames_place_the_uav_where_the_log_says(self):
        for sample in self.read["tf"]:
            row = self.by_time[sample["logTime"]]
            world_ned, ned_uav = sample["msg"]["transforms"]
            self.assertEqual((world_ned["parent_frame_id"], world_ned["child_frame_id"]), ("world", "ned"))
            self.assertEqual((ned_uav["parent_frame_id"], ned_uav["child_frame_id"]), ("ned", "uav"))
            # world is z up: north is world +y, east +x, down -z
            q = world_ned["rotation"]
            rot = Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]])
            np.testing.assert_allclose(rot.apply([[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
                                       [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-15)
            t = ned_uav["translation"]
            self.assertEqual([t["x"], t["y"], t["z"]], [float(row[c]) for c in ("p_n_m", "p_e_m", "p_d_m")])
            # body to NED, Z-Y-X Euler angles (scipy's own composition), up to the quaternion's sign
            q = ned_uav["rotation"]
            ours = Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]])
            ref = Rotation.from_euler("ZYX", [float(row["yaw_rad"]), float(row["pitch_rad"]), float(row["roll_rad"])])
            self.assertLess((ours.inv() * ref).magnitude(), 1e-12)

    def test_the_scene_puts_load_cable_reference_and_wind_where_the_log_says(self):
        length = self.length
        for sample in self.read["scene"]:
            row = self.by_time[sample["logTime"]]
            ents = {e["id"]: e for e in sample["msg"]["entities"]}
            self.assertTrue({"uav", "load", "reference", "wind"} <= set(ents))
            self.assertEqual(ents["uav"]["frame_id"], "uav")
            self.assertTrue(ents["uav"]["frame_locked"])
            p = np.array([float(row[c]) for c in ("p_n_m", "p_e_m", "p_d_m")])
            phi, theta = float(row["phi_L_rad"]), float(row["theta_L_rad"])
            # the load at p + L n, n from the load angles (docs/model.md)
            n = np.array([math.sin(theta), -math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)])
            load = ents["load"]["spheres"][0]["pose"]["position"]
            np.testing.assert_allclose([load["x"], load["y"], load["z"]], p + length * n, atol=1e-9)
            cable = ents["load"]["lines"][0]["points"]
            np.testing.assert_allclose([cable[0]["x"], cable[0]["y"], cable[0]["z"]], p, atol=0)
            ref = ents["reference"]["spheres"][0]["pose"]["position"]
            self.assertEqual([ref["x"], ref["y"], ref["z"]], [float(row[c]) for c in ("r_n_m", "r_e_m", "r_d_m")])
            air = np.array([float(row[c]) for c in ("air_n_mps", "air_e_mps", "air_d_mps")])
            arrow = ents["wind"]["arrows"][0]
            q = arrow["pose"]["orientation"]
            direction = Rotation.from_quat([q["x"], q["y"], q["z"], q["w"]]).apply([1, 0, 0])
            np.testing.assert_allclose(direction, air / np.linalg.norm(air), atol=1e-12)
            self.assertAlmostEqual(arrow["shaft_length"], 0.5 * np.linalg.norm(air), places=12)
        # the route's waypoints, at the first step
        first = {e["id"]: e for e in self.read["first"]["/slung/scene"]["entities"]}
        self.assertIn("route", first)
        self.assertGreater(len(first["route"]["spheres"]), 1)


class Format(unittest.TestCase):
    def test_mcap_alone_and_a_bad_format(self):
        tmp = tempfile.mkdtemp(prefix="slung_mcap_fmt_")
        try:
            step = os.path.join(ROOT, "scenarios", "step.yaml")
            r = subprocess.run([SLUNG, "run", step, "--set", "simulation.duration=2", "--format", "mcap", "--out", tmp],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertTrue(os.path.isfile(os.path.join(tmp, "log.mcap")))
            self.assertFalse(os.path.exists(os.path.join(tmp, "log.csv")))
            self.assertIn("log.mcap", r.stdout)
            with open(os.path.join(tmp, "log.mcap"), "rb") as fh:
                data = fh.read()
            self.assertEqual(data[:8], b"\x89MCAP0\r\n")
            self.assertEqual(data[-8:], b"\x89MCAP0\r\n")
            r = subprocess.run([SLUNG, "run", step, "--format", "csv,mcapp", "--out", tmp], capture_output=True,
                               text=True)
            self.assertEqual(r.returncode, 2)
            self.assertIn("'mcapp' is not a log format", r.stderr)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
