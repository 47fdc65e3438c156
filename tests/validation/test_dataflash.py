#!/usr/bin/python3
"""slung's DataFlash reader against independent readers, on the real ArduCopter SITL log of
tests/data: a decoder written here from the format's description (struct, little-endian),
always; and ArduPilot's own pymavlink DFReader where SLUNG_PYMAVLINK names a directory that
holds pymavlink (e.g. an ArduPilot checkout's modules/mavlink), skipped otherwise. Every
value of IMU, ATT, XKF1, SLUP and PARM that `slung dump` prints must be the same number.
Then `slung estimate` on that log, and on hostile copies of it."""

import csv
import io
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import unittest

CLI = os.environ.get("SLUNG_CLI", "slung")
SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LOG = os.path.join(SRC, "tests", "data", "arducopter_payload_step.bin")
SCENARIO = os.path.join(SRC, "scenarios", "sitl_payload_step.yaml")
TYPES = ["IMU", "ATT", "XKF1", "SLUP", "PARM"]


def read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def write(path, blob):
    with open(path, "wb") as f:
        f.write(blob)

# the format characters: struct code and scale (ArduPilot's LogStructure.h conventions)
CODES = {"b": ("b", 1), "B": ("B", 1), "M": ("B", 1), "h": ("h", 1), "H": ("H", 1),
         "i": ("i", 1), "I": ("I", 1), "f": ("f", 1), "d": ("d", 1), "q": ("q", 1),
         "Q": ("Q", 1), "c": ("h", 0.01), "C": ("H", 0.01), "e": ("i", 0.01),
         "E": ("I", 0.01), "L": ("i", 1e-7), "n": ("4s", None), "N": ("16s", None),
         "Z": ("64s", None), "a": ("64s", None)}


def decode_here(path, wanted):
    """Every message of the wanted types: {type: (columns, [row, ...])}."""
    data = read(path, "rb")
    fmts = {128: ("FMT", 89, "BBnNZ", ["Type", "Length", "Name", "Format", "Columns"])}
    out = {}
    pos = 0
    while pos + 3 <= len(data):
        assert data[pos] == 0xA3 and data[pos + 1] == 0x95, pos
        name, length, fmt, cols = fmts[data[pos + 2]]
        if pos + length > len(data):
            break
        body = data[pos + 3:pos + length]
        values, off = [], 0
        for c in fmt:
            code, scale = CODES[c]
            v = struct.unpack_from("<" + code, body, off)[0]
            off += struct.calcsize("<" + code)
            if scale is None:
                v = v.split(b"\0")[0].decode("ascii", "replace")
            else:
                v = v * scale
            values.append(v)
        if name == "FMT":
            fmts[values[0]] = (values[2], values[1], values[3], values[4].split(","))
        if name in wanted:
            out.setdefault(name, (cols, []))[1].append(values)
        pos += length
    return out


def dump(path, msg):
    p = subprocess.run([CLI, "dump", path, msg], capture_output=True, text=True, check=True)
    rows = list(csv.reader(io.StringIO(p.stdout)))
    return rows[0], rows[1:]


def same(a, b):
    """A number slung printed (%.17g) against one read here, or the same text."""
    if isinstance(b, str):
        return a == b
    x = float(a)
    if math.isnan(x) or math.isnan(b):
        return math.isnan(x) and math.isnan(b)
    return x == b or abs(x - b) <= 1e-12 * max(1.0, abs(b))


class AgainstAnIndependentDecoder(unittest.TestCase):
    def test_every_value_is_the_same(self):
        here = decode_here(LOG, set(TYPES))
        for t in TYPES:
            cols, rows = dump(LOG, t)
            want_cols, want_rows = here[t]
            self.assertEqual(cols, want_cols, t)
            self.assertEqual(len(rows), len(want_rows), t)
            for r, w in zip(rows, want_rows):
                for a, b in zip(r, w):
                    self.assertTrue(same(a, b), "%s: %s against %r" % (t, a, b))


@unittest.skipUnless(os.environ.get("SLUNG_PYMAVLINK"), "SLUNG_PYMAVLINK not set")
class AgainstPymavlink(unittest.TestCase):
    def test_every_value_is_the_same_as_dfreader_reads_it(self):
        sys.path.insert(0, os.environ["SLUNG_PYMAVLINK"])
        from pymavlink import DFReader  # pylint: disable=import-outside-toplevel
        reader = DFReader.DFReader_binary(LOG)
        theirs = {t: [] for t in TYPES}
        while True:
            m = reader.recv_msg()
            if m is None:
                break
            if m.get_type() in theirs:
                theirs[m.get_type()].append(m)
        compared = 0
        for t in TYPES:
            cols, rows = dump(LOG, t)
            self.assertEqual(len(rows), len(theirs[t]), t)
            for r, m in zip(rows, theirs[t]):
                for c, a in zip(cols, r):
                    b = getattr(m, c)
                    if isinstance(b, bytes):
                        b = b.decode("ascii", "replace")
                    if not isinstance(b, str):
                        b = float(b)
                    self.assertTrue(same(a, b), "%s.%s: %s against %r" % (t, c, a, b))
                    compared += 1
        print("compared %d values with DFReader" % compared, file=sys.stderr)
        self.assertGreater(compared, 50000)


class Estimate(unittest.TestCase):
    def run_estimate(self, log, *sets):
        out = tempfile.mkdtemp()
        cmd = [CLI, "estimate", log, "--scenario", SCENARIO, "--out", out,
               "--set", "estimator.type=imu", "--set", "wind.drag_area=0.4"]
        for s in sets:
            cmd += ["--set", s]
        p = subprocess.run(cmd, capture_output=True, text=True)
        return p, out

    def test_the_estimate_against_the_payloads_truth(self):
        p, out = self.run_estimate(LOG)
        self.assertEqual(p.returncode, 0, p.stderr)
        j = json.loads(read(os.path.join(out, "estimate.json")))
        self.assertLess(j["truth"]["theta_rms_deg"], 1.0)
        self.assertLess(j["truth"]["phi_rms_deg"], 1.0)
        self.assertEqual(j["restarts"], 0)
        rows = list(csv.DictReader(io.StringIO(read(os.path.join(out, "estimate.csv")))))
        self.assertEqual(len(rows), j["estimated_samples"])
        # the truth columns are the payload's own direction (SLUP), checked here
        err = [float(r["theta_L_deg"]) - float(r["truth_theta_L_deg"]) for r in rows[200:]
               if r["truth_theta_L_deg"]]
        rms = math.sqrt(sum(e * e for e in err) / len(err))
        self.assertAlmostEqual(rms, j["truth"]["theta_rms_deg"], delta=0.05)

    def test_slung_plot_draws_the_estimate_against_the_truth(self):
        p, out = self.run_estimate(LOG)
        self.assertEqual(p.returncode, 0, p.stderr)
        report = tempfile.mkdtemp()
        q = subprocess.run([CLI, "plot", out, "--out", report], capture_output=True, text=True)
        self.assertEqual(q.returncode, 0, q.stderr)
        for name in ("estimate_angles.png", "estimate_error.png"):
            self.assertTrue(os.path.isfile(os.path.join(report, "figures", name)), q.stdout)
        self.assertIn("estimate_angles.png", read(os.path.join(report, "index.html")))

    def test_hostile_copies_are_refused_with_the_offset_or_read(self):
        data = read(LOG, "rb")
        d = tempfile.mkdtemp()
        cases = {
            "truncated": data[:len(data) // 2 + 7],
            "swapped_header": data[1:2] + data[0:1] + data[2:],
            "lying_fmt": data[:4] + bytes([data[4] + 8]) + data[5:],
            "zeros": bytes(1 << 20),
        }
        for name, blob in cases.items():
            path = os.path.join(d, name + ".bin")
            write(path, blob)
            p, _ = self.run_estimate(path)
            if name == "truncated":
                self.assertEqual(p.returncode, 0, p.stderr)
                self.assertIn("cut off", p.stderr)
            else:
                self.assertEqual(p.returncode, 2, (name, p.stdout, p.stderr))
                self.assertIn(name + ".bin", p.stderr)
                self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)


class CsvLog(unittest.TestCase):
    """slung's own log.csv through the column map of tests/data: the estimate against the log's
    true load angles; the same flight rewritten here in ENU/FLU with a quaternion gives the same
    estimate; a pose-only map (no IMU: the pseudo-IMU from the position) still follows."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp()
        flight = os.path.join(SRC, "scenarios", "step_flight.yaml")
        p = subprocess.run([CLI, "run", flight, "--out", cls.dir, "-q"], capture_output=True,
                           text=True)
        assert p.returncode == 0, p.stderr
        cls.flight = flight
        cls.log = os.path.join(cls.dir, "log.csv")

    def estimate(self, log, map_path):
        out = tempfile.mkdtemp()
        p = subprocess.run([CLI, "estimate", log, "--map", map_path, "--scenario", self.flight,
                            "--set", "estimator.type=imu", "--out", out],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        return json.loads(read(os.path.join(out, "estimate.json"))), out

    def test_slungs_own_log_with_its_map(self):
        j, _ = self.estimate(self.log, os.path.join(SRC, "tests", "data", "slung_log_map.yaml"))
        self.assertEqual(j["format"], "CSV with a column map")
        # step_flight's IMU (0.05 m/s^2 noise, bias, gusts): measured 0.38 / 0.46 deg RMS
        self.assertLess(j["truth"]["phi_rms_deg"], 1.0)
        self.assertLess(j["truth"]["theta_rms_deg"], 1.0)
        self.assertLess(j["truth_smoothed"]["theta_rms_deg"], j["truth"]["theta_rms_deg"])

    def test_enu_flu_and_a_quaternion_are_the_same_flight(self):
        rows = list(csv.DictReader(io.StringIO(read(self.log))))
        path = os.path.join(self.dir, "enu.csv")
        with open(path, "w") as f:
            f.write("time_ms,qw,qx,qy,qz,fx,fy,fz,x,y,z,vx,vy,vz,lx,ly,lz\n")
            for r in rows:
                roll, pitch, yaw = (float(r[k]) for k in ("roll_rad", "pitch_rad", "yaw_rad"))
                # R_ned_frd = Rz Ry Rx; R_enu_flu = T R T' with T = ENU<-NED, FLU<-FRD
                cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                                          math.sin(pitch), math.cos(yaw), math.sin(yaw))
                R = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]]
                tw = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]
                tb = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]
                M = [[sum(tw[i][a] * R[a][b] * tb[b][j] for a in range(3) for b in range(3))
                      for j in range(3)] for i in range(3)]
                w = math.sqrt(max(0.0, 1 + M[0][0] + M[1][1] + M[2][2])) / 2
                q = [w, (M[2][1] - M[1][2]) / (4 * w), (M[0][2] - M[2][0]) / (4 * w),
                     (M[1][0] - M[0][1]) / (4 * w)]
                fx, fy, fz = (float(r[k]) for k in ("imu_f_x_mps2", "imu_f_y_mps2", "imu_f_z_mps2"))
                pn, pe, pd = (float(r[k]) for k in ("p_n_m", "p_e_m", "p_d_m"))
                vn, ve, vd = (float(r[k]) for k in ("v_n_mps", "v_e_mps", "v_d_mps"))
                ph, th = float(r["phi_L_rad"]), float(r["theta_L_rad"])
                # the load 4.2 m along n = (sin th, -sin ph cos th, cos ph cos th) in NED
                ln, le, ld = (pn + 4.2 * math.sin(th), pe - 4.2 * math.sin(ph) * math.cos(th),
                              pd + 4.2 * math.cos(ph) * math.cos(th))
                vals = [1000 * float(r["t_s"])] + q + [fx, -fy, -fz, pe, pn, -pd, ve, vn, -vd,
                                                       le, ln, -ld]
                f.write(",".join(repr(v) for v in vals) + "\n")
        map_path = os.path.join(self.dir, "enu.yaml")
        write(map_path, (
            "time: {column: time_ms, unit: ms}\nframe: enu\nbody: flu\n"
            "attitude: {quaternion: [qw, qx, qy, qz]}\nimu: {accel: [fx, fy, fz]}\n"
            "position: {columns: [x, y, z]}\nvelocity: {columns: [vx, vy, vz]}\n"
            "payload: {position: [lx, ly, lz]}\n").encode())
        a, da = self.estimate(self.log, os.path.join(SRC, "tests", "data", "slung_log_map.yaml"))
        b, db = self.estimate(path, map_path)
        self.assertAlmostEqual(a["truth"]["theta_rms_deg"], b["truth"]["theta_rms_deg"], places=4)
        ra = list(csv.DictReader(io.StringIO(read(os.path.join(da, "estimate.csv")))))
        rb = list(csv.DictReader(io.StringIO(read(os.path.join(db, "estimate.csv")))))
        self.assertEqual(len(ra), len(rb))
        worst = max(abs(float(x["theta_L_deg"]) - float(y["theta_L_deg"])) for x, y in zip(ra, rb))
        self.assertLess(worst, 1e-6)

    def test_pose_only_through_the_pseudo_imu(self):
        map_path = os.path.join(self.dir, "pose.yaml")
        write(map_path, (
            "time: {column: t_s}\nattitude: {euler: [roll_rad, pitch_rad, yaw_rad]}\n"
            "position: {columns: [p_n_m, p_e_m, p_d_m]}\n"
            "payload: {angles: [phi_L_rad, theta_L_rad]}\npseudo_imu_window: 0.1\n").encode())
        j, _ = self.estimate(self.log, map_path)
        # the true position at 50 Hz twice differentiated: measured 0.5 / 0.6 deg RMS
        self.assertLess(j["truth"]["theta_rms_deg"], 2.0)
        self.assertEqual(j["restarts"], 0)


if __name__ == "__main__":
    unittest.main()
