#!/usr/bin/python3
"""A ROS 2 bag (MCAP storage, CDR messages) of a slung flight, written from the specs
(mcap.dev/spec; OMG CDR as ROS 2's rmw writes it; the ROS 2 message definitions) for the
reader's tests: the vehicle's pose as a motion-capture system records it (/mocap/pose,
geometry_msgs/PoseStamped, world ENU, body FLU) with stamp jitter, position noise and dropped
frames, optionally the IMU (/imu, sensor_msgs/Imu, FLU) and the payload's pose (/payload/pose,
the truth). Reads DIR/log.csv and DIR/scenario.yaml of `slung run ... --out DIR`.

    tools/ros2_bag_write.py DIR bag.mcap [--imu] [--zstd | --lz4] [--big-endian] [--unchunked]
        [--rate HZ] [--jitter S] [--noise M] [--drop P] [--seed N]
"""
import argparse
import csv
import math
import random
import struct
import zlib

import numpy as np
import yaml
from scipy.spatial.transform import Rotation

MAGIC = b"\x89MCAP0\r\n"

SCHEMAS = {
    "geometry_msgs/msg/PoseStamped": "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
    "sensor_msgs/msg/Imu": ("std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
                            "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
                            "float64[9] angular_velocity_covariance\n"
                            "geometry_msgs/Vector3 linear_acceleration\n"
                            "float64[9] linear_acceleration_covariance\n"),
}


class Cdr:
    """CDR: the encapsulation header, then fields aligned to their size from after it."""

    def __init__(self, big=False):
        self.big = big
        self.b = bytearray(b"\x00\x00\x00\x00" if big else b"\x00\x01\x00\x00")

    def align(self, n):
        while (len(self.b) - 4) % n:
            self.b.append(0)

    def put(self, fmt, v):
        size = struct.calcsize(fmt)
        self.align(size)
        self.b += struct.pack((">" if self.big else "<") + fmt, v)

    def string(self, s):
        data = s.encode() + b"\x00"
        self.put("I", len(data))
        self.b += data

    def header(self, ns, frame):
        self.put("i", ns // 1_000_000_000)
        self.put("I", ns % 1_000_000_000)
        self.string(frame)

    def doubles(self, values):
        for v in values:
            self.put("d", float(v))


def pose_stamped(ns, frame, p, q, big):
    c = Cdr(big)
    c.header(ns, frame)
    c.doubles(p)
    c.doubles(q)  # x, y, z, w
    return bytes(c.b)


def imu_msg(ns, frame, q, w, a, big):
    c = Cdr(big)
    c.header(ns, frame)
    c.doubles(q)
    c.doubles([0.0] * 9)
    c.doubles(w)
    c.doubles([0.0] * 9)
    c.doubles(a)
    c.doubles([0.0] * 9)
    return bytes(c.b)


def record(op, content):
    return struct.pack("<BQ", op, len(content)) + content


def s(text):
    data = text.encode() if isinstance(text, str) else text
    return struct.pack("<I", len(data)) + data


def crc(b):
    return zlib.crc32(b) & 0xFFFFFFFF


T = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]], float)  # ENU <-> NED
D = np.diag([1.0, -1.0, -1.0])                            # FLU <-> FRD


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("out")
    ap.add_argument("--imu", action="store_true")
    ap.add_argument("--zstd", action="store_true", help="zstd chunks (python3-zstandard)")
    ap.add_argument("--lz4", action="store_true", help="lz4 chunks, an LZ4 frame (python3-lz4)")
    ap.add_argument("--big-endian", action="store_true")
    ap.add_argument("--unchunked", action="store_true")
    ap.add_argument("--rate", type=float, default=100.0, help="motion capture [Hz]")
    ap.add_argument("--jitter", type=float, default=0.0005, help="stamp jitter, sigma [s]")
    ap.add_argument("--noise", type=float, default=0.0002, help="position noise, sigma [m]")
    ap.add_argument("--drop", type=float, default=0.02, help="dropped frames, fraction")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--chunk", type=int, default=1 << 16, help="bytes of records per chunk")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    with open(f"{a.run_dir}/log.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    with open(f"{a.run_dir}/scenario.yaml") as fh:
        length = yaml.safe_load(fh)["load"]["length"]
    t0 = 1_700_000_000 * 1_000_000_000  # the epoch stamps of a real bag
    msgs = []  # (log time ns, channel, data)
    next_mocap = 0.0
    last_imu = None
    for r in rows:
        t = float(r["t_s"])
        p_N = np.array([float(r["p_n_m"]), float(r["p_e_m"]), float(r["p_d_m"])])
        rpy = [float(r["roll_rad"]), float(r["pitch_rad"]), float(r["yaw_rad"])]
        R_NB = Rotation.from_euler("ZYX", rpy[::-1]).as_matrix()
        q_ENU_FLU = Rotation.from_matrix(T @ R_NB @ D).as_quat()  # x, y, z, w
        ns = t0 + round(t * 1e9)
        sample = tuple(r[f"imu_{m}_{k}_{u}"] for m, u in (("f", "mps2"), ("w", "radps")) for k in "xyz")
        if a.imu and sample != last_imu:  # a new IMU sample (the log holds the last between them)
            last_imu = sample
            f = D @ np.array([float(x) for x in sample[:3]])
            w = D @ np.array([float(x) for x in sample[3:]])
            msgs.append((ns, 2, imu_msg(ns, "imu_link", q_ENU_FLU, w, f, a.big_endian)))
        if t + 1e-9 < next_mocap:
            continue
        next_mocap += 1.0 / a.rate
        if rng.random() < a.drop:
            continue
        st = ns + round(rng.gauss(0.0, a.jitter) * 1e9)
        phi, theta = float(r["phi_L_rad"]), float(r["theta_L_rad"])
        n = np.array([math.sin(theta), -math.sin(phi) * math.cos(theta), math.cos(phi) * math.cos(theta)])
        load_N = p_N + length * n
        noisy = p_N + np.array([rng.gauss(0.0, a.noise) for _ in range(3)])
        msgs.append((ns, 1, pose_stamped(st, "world", T @ noisy, q_ENU_FLU, a.big_endian)))
        msgs.append((ns, 3, pose_stamped(st, "world", T @ load_N, [0, 0, 0, 1], a.big_endian)))
    msgs.sort(key=lambda m: (m[0], m[1]))

    out = bytearray(MAGIC)
    out += record(0x01, s("ros2") + s("slung tools/ros2_bag_write.py"))
    defs = bytearray()
    names = ["geometry_msgs/msg/PoseStamped", "sensor_msgs/msg/Imu"]
    for i, name in enumerate(names, 1):
        defs += record(0x03, struct.pack("<H", i) + s(name) + s("ros2msg") + s(SCHEMAS[name]))
    topics = [(1, 1, "/mocap/pose"), (2, 2, "/imu"), (3, 1, "/payload/pose")]
    for cid, sid, topic in topics:
        defs += record(0x04, struct.pack("<HH", cid, sid) + s(topic) + s("cdr") + struct.pack("<I", 0))
    out += defs
    seq = {}

    def message(ns, cid, data):
        seq[cid] = seq.get(cid, 0) + 1
        return record(0x05, struct.pack("<HIQQ", cid, seq[cid], ns, ns) + data)

    if a.unchunked:
        for m in msgs:
            out += message(*m)
    else:
        def flush(buf, start, end):
            if not buf:
                return
            raw = bytes(buf)
            if a.zstd:
                import zstandard
                comp, name = zstandard.ZstdCompressor().compress(raw), "zstd"
            elif a.lz4:
                import lz4.frame
                comp, name = lz4.frame.compress(raw), "lz4"
            else:
                comp, name = raw, ""
            out.extend(record(0x06, struct.pack("<QQQI", start, end, len(raw), crc(raw)) + s(name) +
                              struct.pack("<Q", len(comp)) + comp))
        buf, start, end = bytearray(), None, None
        for m in msgs:
            if start is None:
                start = m[0]
            end = m[0]
            buf += message(*m)
            if len(buf) >= a.chunk:
                flush(buf, start, end)
                buf, start = bytearray(), None
        flush(buf, start, end)
    out += record(0x0C, s("rosbag2") + s(s("serialized_bag_info") + s("{}")))
    out += record(0x0F, struct.pack("<I", crc(bytes(out))))
    out += record(0x02, struct.pack("<QQI", 0, 0, 0))
    out += MAGIC
    with open(a.out, "wb") as fh:
        fh.write(out)


if __name__ == "__main__":
    main()
