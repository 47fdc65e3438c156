#!/usr/bin/python3
"""Keep some messages of a MAVLink telemetry log (.tlog), record for record.

Each record (an 8-byte big-endian time, then a MAVLink v1 or v2 frame) whose message id is
one of those named is kept byte for byte; the rest is dropped. Used to make the test fixtures
under tests/data small from the flight.tlog that `slung fly` recorded against the real
ArduCopter SITL (docs/estimation.md).

  tools/tlog_trim.py IN.tlog OUT.tlog 0 30 32 33 105 22

Written from the format's description (v2: 0xFD len incompat compat seq sys comp msgid(3)
payload crc(2) [signature(13)]; v1: 0xFE len seq sys comp msgid payload crc(2));
independent of slung's C++ reader. It checks no checksum: a record it cannot frame stops it.
"""
import sys


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    src, dst, wanted = argv[1], argv[2], {int(a) for a in argv[3:]}
    data = open(src, "rb").read()
    out = bytearray()
    pos = kept = 0
    while pos + 8 + 3 <= len(data):
        f = pos + 8
        if data[f] == 0xFD:
            size = 10 + data[f + 1] + 2 + (13 if data[f + 2] & 1 else 0)
            msgid = data[f + 7] | data[f + 8] << 8 | data[f + 9] << 16
        elif data[f] == 0xFE:
            size = 6 + data[f + 1] + 2
            msgid = data[f + 5]
        else:
            sys.exit("%s: offset %d: not a record" % (src, pos))
        if f + size > len(data):
            break  # a last record cut off
        if msgid in wanted:
            out += data[pos:f + size]
            kept += 1
        pos = f + size
    open(dst, "wb").write(out)
    print("%s: %d records, %d bytes" % (dst, kept, len(out)))


if __name__ == "__main__":
    main(sys.argv)
