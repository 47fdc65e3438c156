#!/usr/bin/python3
"""Write a synthetic MAVLink telemetry log (.tlog) of a hovering vehicle whose load swings 5 deg
at 0.22 Hz: HIGHRES_IMU at RATE Hz, ATTITUDE at a quarter of it, LOCAL_POSITION_NED at an
eighth, for SECONDS. Written from the MAVLink specification (v2 frames, CRC-16/MCRF4XX with
CRC_EXTRA), for timing slung estimate on a long log (docs/performance.md):

  tools/tlog_synthetic.py OUT.tlog [SECONDS=600] [RATE=400]
"""
import math
import struct
import sys

CRC_EXTRA = {0: 50, 30: 39, 32: 185, 105: 93}


def crc(data, c=0xFFFF):
    for b in data:
        tmp = b ^ (c & 0xFF)
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        c = ((c >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return c


def frame(msgid, payload):
    p = payload.rstrip(b"\0") or b"\0"  # v2 truncation, one byte kept
    body = bytes([len(p), 0, 0, 0, 1, 1, msgid & 0xFF, (msgid >> 8) & 0xFF, 0]) + p
    return b"\xfd" + body + struct.pack("<H", crc(body + bytes([CRC_EXTRA[msgid]])))


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    seconds = float(argv[2]) if len(argv) > 2 else 600.0
    rate = float(argv[3]) if len(argv) > 3 else 400.0
    t0 = 1766400000 * 10**6
    out = bytearray(struct.pack(">Q", t0) + frame(0, struct.pack("<IBBBBB", 0, 2, 3, 0, 0, 3)))
    w = 2 * math.pi * 0.22
    step = int(round(1e6 / rate))
    for k in range(int(seconds * rate)):
        tus = k * step
        boot = tus + 10**6
        imu = struct.pack("<Q13fH", boot, 0.8 * math.sin(w * tus * 1e-6), 0, -9.81, *([0.0] * 10), 0x3F)
        out += struct.pack(">Q", t0 + tus + 300) + frame(105, imu + b"\0")
        if k % 4 == 0:
            out += struct.pack(">Q", t0 + tus + 400) + frame(30, struct.pack("<I6f", boot // 1000, *([0.0] * 6)))
        if k % 8 == 0:
            out += struct.pack(">Q", t0 + tus + 500) + frame(32, struct.pack("<I6f", boot // 1000, *([0.0] * 6)))
    with open(argv[1], "wb") as f:
        f.write(out)
    print("%s: %d bytes" % (argv[1], len(out)))


if __name__ == "__main__":
    main(sys.argv)
