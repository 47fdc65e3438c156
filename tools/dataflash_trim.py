#!/usr/bin/python3
"""Keep some message types of an ArduPilot DataFlash log (.bin), byte for byte.

Every FMT, FMTU, UNIT and MULT message is kept (so the result describes itself), with the
messages of the types named; the rest is dropped. Used to make the test fixtures under
tests/data small from logs recorded by the real ArduCopter SITL (docs/estimation.md).

  tools/dataflash_trim.py IN.bin OUT.bin IMU ATT SLUP PARM XKF1 CTUN

Written from the format's description (a 3-byte header 0xA3 0x95 <type>; FMT, type 128,
gives each type's length); independent of slung's C++ reader.
"""
import sys

KEEP_ALWAYS = {"FMT", "FMTU", "UNIT", "MULT"}


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    src, dst, wanted = argv[1], argv[2], set(argv[3:]) | KEEP_ALWAYS
    data = open(src, "rb").read()
    lengths = {128: 89}
    names = {128: "FMT"}
    out = bytearray()
    pos = 0
    while pos + 3 <= len(data):
        if data[pos] != 0xA3 or data[pos + 1] != 0x95:
            sys.exit("%s: offset %d: not a message header" % (src, pos))
        t = data[pos + 2]
        if t not in lengths:
            sys.exit("%s: offset %d: type %d has no FMT" % (src, pos, t))
        n = lengths[t]
        if pos + n > len(data):
            break  # a cut-off last message: dropped
        msg = data[pos:pos + n]
        if t == 128:
            ftype, flen = msg[3], msg[4]
            fname = msg[5:9].split(b"\0")[0].decode("ascii")
            lengths[ftype] = flen
            names[ftype] = fname
        if names[t] in wanted:
            out += msg
        pos += n
    open(dst, "wb").write(bytes(out))
    print("%s: %d of %d bytes kept" % (dst, len(out), len(data)))


if __name__ == "__main__":
    main(sys.argv)
