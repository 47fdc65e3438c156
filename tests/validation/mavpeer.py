"""A scripted MAVLink v2 autopilot for the flight tests: it answers `slung fly` on 127.0.0.1
with the messages a test chooses, so that a test can play a misbehaving vehicle. Frames are
written from the public specification (header, payload in wire order, CRC-16/MCRF4XX with
the message's CRC_EXTRA), independently of slung's codec."""
import math
import socket
import struct
import time

# id: (CRC_EXTRA, payload format in wire order)
MESSAGES = {
    0: (50, "<IBBBBB"),        # HEARTBEAT: custom_mode, type, autopilot, base_mode, status, version
    30: (39, "<I6f"),          # ATTITUDE: time_boot_ms, roll, pitch, yaw, rates
    32: (185, "<I6f"),         # LOCAL_POSITION_NED: time_boot_ms, x, y, z, vx, vy, vz
    250: (49, "<Q3f10s"),      # DEBUG_VECT: time_usec, x, y, z, name
}


def crc16(data, crc=0xFFFF):
    for b in data:
        t = b ^ (crc & 0xFF)
        t = (t ^ (t << 4)) & 0xFF
        crc = ((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4)) & 0xFFFF
    return crc


class Peer:
    """Binds 127.0.0.1:port and, once `slung fly` has sent its first frame, talks back."""

    def __init__(self, port, sysid=1, compid=1):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(10.0)
        self.sysid, self.compid, self.seq, self.addr = sysid, compid, 0, None

    def wait_for_fly(self):
        _, self.addr = self.sock.recvfrom(2048)
        self.sock.setblocking(False)

    def send(self, msgid, *fields):
        extra, fmt = MESSAGES[msgid]
        payload = struct.pack(fmt, *fields)
        header = struct.pack("<BBBBBBB", len(payload), 0, 0, self.seq & 0xFF, self.sysid, self.compid,
                             msgid & 0xFF) + struct.pack("<H", msgid >> 8)
        crc = crc16(bytes([extra]), crc16(header + payload))
        self.sock.sendto(b"\xfd" + header + payload + struct.pack("<H", crc), self.addr)
        self.seq += 1
        try:  # drain what fly sends, so that its socket never blocks
            while self.sock.recv(2048):
                pass
        except BlockingIOError:
            pass

    def heartbeat(self, custom_mode):
        self.send(0, custom_mode, 2, 3, 0x89, 4, 3)  # quadrotor, ArduPilot, armed + guided

    def state(self, t, p=(0.0, 0.0, -10.0), v=(0.0, 0.0, 0.0), angles=(0.0, 0.0)):
        ms = int(t * 1000)
        self.send(32, ms, *p, *v)
        self.send(30, ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.send(250, int(t * 1e6), angles[0], angles[1], 0.0, b"LOAD_ANG\0\0")

    def play(self, seconds, step, custom_mode=4, with_state=True, rate=50.0):
        """Heartbeats (10 Hz) and, optionally, state at `rate` for `seconds` [s] of real time."""
        t0 = time.monotonic()
        k = 0
        while time.monotonic() - t0 < seconds:
            t = time.monotonic() - t0
            if k % max(1, int(rate / 10)) == 0:
                self.heartbeat(custom_mode)
            if with_state:
                step(self, t)
            k += 1
            time.sleep(1.0 / rate)

    def close(self):
        self.sock.close()


def hover(peer, t):
    peer.state(t)


assert math.isfinite(crc16(b"123456789")) and crc16(b"123456789") == 0x6F91  # the check value
