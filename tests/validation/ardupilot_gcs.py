"""The ground station's side of the ArduCopter SITL tests (issue 16): a MAVLink v2 client of
one of SITL's TCP serial ports, written from the public specification (mavpeer's CRC),
independently of slung's codec. In a thread of its own it sends a ground station's
HEARTBEAT, asks for the streams it records, answers the vehicle's TERRAIN_REQUEST with flat
ground at the home altitude (ArduPilot's simulated slung payload finds the ground through
the vehicle's terrain data, and without them it never falls below the vehicle), and plays
the pilot: a mode change at a given time. It records the vehicle's HEARTBEAT,
LOCAL_POSITION_NED and GLOBAL_POSITION_INT, and the payload's GLOBAL_POSITION_INT, each with
its arrival time. SITL binds all addresses; this client talks to 127.0.0.1 only."""
import math
import os
import socket
import struct
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mavpeer import crc16  # noqa: E402

# id: (CRC_EXTRA, payload format in wire order), from the MAVLink common message set
MSG = {
    0: (50, "<IBBBBB"),         # HEARTBEAT
    32: (185, "<I6f"),          # LOCAL_POSITION_NED
    33: (104, "<IiiiihhhH"),    # GLOBAL_POSITION_INT
    70: (124, "<8HBB"),         # RC_CHANNELS_OVERRIDE: chan1..8_raw, target system, component
    76: (152, "<7fHBBB"),       # COMMAND_LONG
    77: (143, "<HB"),           # COMMAND_ACK (the base fields)
    84: (143, "<I11fHBBB"),     # SET_POSITION_TARGET_LOCAL_NED
    133: (6, "<QiiH"),          # TERRAIN_REQUEST: mask, lat, lon, grid_spacing
    134: (229, "<iiH16hB"),     # TERRAIN_DATA: lat, lon, grid_spacing, data, gridbit
    253: (83, "<B50s"),         # STATUSTEXT (severity, text)
}
EARTH_RADIUS = 6378137.0


class Link:
    """A TCP MAVLink link as system `sysid` (250 unless told), component 191 (not slung's
    255/191). ArduPilot takes RC_CHANNELS_OVERRIDE only from its ground station, system 255."""

    def __init__(self, port, wait=30.0, sysid=250):
        deadline = time.monotonic() + wait
        while True:
            try:
                self.sock = socket.create_connection(("127.0.0.1", port), timeout=1)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        self.sock.settimeout(0.05)
        self.buf = b""
        self.seq = 0
        self.sysid = sysid
        self.lock = threading.Lock()

    def send(self, msgid, *fields):
        extra, fmt = MSG[msgid]
        payload = struct.pack(fmt, *fields)
        header = struct.pack("<BBBBBBB", len(payload), 0, 0, self.seq & 0xFF, self.sysid, 191, msgid & 0xFF) + \
            struct.pack("<H", msgid >> 8)
        crc = crc16(bytes([extra]), crc16(header + payload))
        with self.lock:
            self.sock.sendall(b"\xfd" + header + payload + struct.pack("<H", crc))
            self.seq += 1

    def command(self, cmd, *params):
        p = list(params) + [0.0] * (7 - len(params))
        self.send(76, *p, cmd, 1, 1, 0)

    def heartbeat(self):
        self.send(0, 0, 6, 8, 0, 0, 3)

    def messages(self, seconds):
        """(msgid, sysid, compid, fields) of each whole frame with a known id, for `seconds`"""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                chunk = self.sock.recv(65536)
                if not chunk:
                    return
                self.buf += chunk
            except socket.timeout:
                pass
            except OSError:
                return
            while True:
                i = self.buf.find(b"\xfd")
                if i < 0:
                    self.buf = b""
                    break
                self.buf = self.buf[i:]
                if len(self.buf) < 12:
                    break
                n, incompat = self.buf[1], self.buf[2]
                size = 10 + n + 2 + (13 if incompat & 1 else 0)
                if len(self.buf) < size:
                    break
                frame, self.buf = self.buf[:size], self.buf[size:]
                msgid = frame[7] | (frame[8] << 8) | (frame[9] << 16)
                if msgid not in MSG:
                    continue
                extra, fmt = MSG[msgid]
                if crc16(bytes([extra]), crc16(frame[1:10 + n])) != struct.unpack("<H", frame[10 + n:12 + n])[0]:
                    continue
                payload = frame[10:10 + n].ljust(struct.calcsize(fmt), b"\0")[:struct.calcsize(fmt)]
                yield msgid, frame[5], frame[6], struct.unpack(fmt, payload)

    def close(self):
        try:
            self.sock.close()
        except OSError:
            pass


class Gcs(threading.Thread):
    """The ground station and pilot, running until stop(). `pilot` is a list of
    (seconds after `arm_clock()`, callable(link)) actions, each run once."""

    def __init__(self, port, payload_sysid=2, sysid=250):
        super().__init__(daemon=True)
        self.link = Link(port, sysid=sysid)
        self.rc = None  # RC_CHANNELS_OVERRIDE sent at 5 Hz while set: (roll, pitch, throttle, yaw)
        self.payload_sysid = payload_sysid
        self.heartbeats, self.local, self.glob, self.payload, self.texts = [], [], [], [], []
        self.acks = []
        self.terrain_served = 0
        self.pilot = []
        self.t0 = None
        self._halt = threading.Event()

    def arm_clock(self, actions):
        self.pilot = sorted(actions, key=lambda a: a[0])
        self.t0 = time.monotonic()

    def stop(self):
        self._halt.set()
        self.join(timeout=5)
        self.link.close()

    def home_alt(self):
        if not self.glob:
            return None
        _, f = self.glob[-1]
        return (f[3] - f[4]) / 1000.0  # alt - relative_alt [m]

    def run(self):
        last_beat = 0.0
        while not self._halt.is_set():
            now = time.monotonic()
            if now - last_beat >= 1.0:
                last_beat = now
                self.link.heartbeat()
                # MAV_CMD_SET_MESSAGE_INTERVAL: what this station records, and the terrain
                # requests (ArduPilot sends them on a link only once asked)
                for msgid, interval in ((32, 1e5), (33, 2e4), (133, 1e6)):
                    self.link.command(511, msgid, interval)
            if self.rc is not None and now - getattr(self, "_rc_at", 0.0) >= 0.2:
                self._rc_at = now
                self.link.send(70, *self.rc, 65535, 65535, 65535, 65535, 1, 1)
            if self.t0 is not None:
                while self.pilot and now - self.t0 >= self.pilot[0][0]:
                    self.pilot.pop(0)[1](self.link)
            for msgid, sysid, compid, f in self.link.messages(0.05):
                t = time.monotonic()
                if sysid == self.payload_sysid and msgid == 33:
                    self.payload.append((t, f))
                elif sysid != 1 or compid != 1:
                    continue
                elif msgid == 0:
                    self.heartbeats.append((t, f))
                elif msgid == 32:
                    self.local.append((t, f))
                elif msgid == 33:
                    self.glob.append((t, f))
                elif msgid == 77:
                    self.acks.append((t, f))
                elif msgid == 253:
                    self.texts.append((t, f[1].split(b"\0")[0].decode(errors="replace")))
                elif msgid == 133 and self.home_alt() is not None:
                    mask, lat, lon, spacing = f
                    h = int(round(self.home_alt()))
                    for bit in range(56):
                        if mask & (1 << bit):
                            self.link.send(134, lat, lon, spacing, *([h] * 16), bit)
                            self.terrain_served += 1

    def mode_now(self):
        return self.heartbeats[-1][1][0] if self.heartbeats else None


def payload_swing(vehicle_fixes, payload_fixes):
    """(time_boot_ms [s], phi_L, theta_L [rad], distance [m]) of each payload fix against the
    vehicle's fix at the same stamp (the latest before it, carried along its velocity), on a
    flat earth: the paper's angles, theta = asin(n_x), phi = atan2(-n_y, n_z) of the unit
    vector from the vehicle to the payload. Fixes are (arrival, GLOBAL_POSITION_INT fields)."""
    vehicle = sorted(f for _, f in vehicle_fixes)
    out, j = [], 0
    for _, p in sorted(payload_fixes, key=lambda x: x[1][0]):
        while j + 1 < len(vehicle) and vehicle[j + 1][0] <= p[0]:
            j += 1
        if not vehicle or vehicle[j][0] > p[0]:
            continue
        v = vehicle[j]
        dt = (p[0] - v[0]) / 1000.0
        lat = math.radians(1e-7 * 0.5 * (p[1] + v[1]))
        north = math.radians(1e-7 * (p[1] - v[1])) * EARTH_RADIUS - 0.01 * v[5] * dt
        east = math.radians(1e-7 * (p[2] - v[2])) * EARTH_RADIUS * math.cos(lat) - 0.01 * v[6] * dt
        down = -(p[3] - v[3]) / 1000.0 - 0.01 * v[7] * dt
        d = math.sqrt(north ** 2 + east ** 2 + down ** 2)
        if d < 0.5 or down <= 0:
            continue
        out.append((p[0] / 1000.0, math.atan2(-east / d, down / d), math.asin(max(-1.0, min(1.0, north / d))), d))
    return out
