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
    22: (220, "<fHH16sB"),     # PARAM_VALUE: value, count, index, id, type
    33: (104, "<IiiiihhhH"),   # GLOBAL_POSITION_INT: time, lat, lon, alt, relative_alt, vx, vy, vz, hdg
    77: (143, "<HB"),          # COMMAND_ACK: command, result
    83: (22, "<I8fB"),         # ATTITUDE_TARGET: time, q, body rates, thrust, type_mask
    133: (6, "<QiiH"),         # TERRAIN_REQUEST: mask, lat, lon, grid_spacing
    134: (229, "<iiH16hB"),    # TERRAIN_DATA: lat, lon, grid_spacing, data[16], gridbit
}


def crc16(data, crc=0xFFFF):
    for b in data:
        t = b ^ (crc & 0xFF)
        t = (t ^ (t << 4)) & 0xFF
        crc = ((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4)) & 0xFFFF
    return crc


class Peer:
    """Binds 127.0.0.1:port and, once `slung fly` has sent its first frame, talks back."""

    def __init__(self, port, sysid=1, compid=1, bind=True):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        if bind:
            self.sock.bind(("127.0.0.1", port))
        else:  # a client of a server on port (e.g. slung sitl)
            self.sock.bind(("127.0.0.1", 0))
            self.addr = ("127.0.0.1", port)
        self.sock.settimeout(10.0)
        self.sysid, self.compid, self.seq = sysid, compid, 0
        if bind:
            self.addr = None
        self.received = []  # (msgid, sysid, compid, payload) of every frame that came in
        self.boot = time.monotonic()  # the peer's clock starts

    def wait_for_fly(self):
        _, self.addr = self.sock.recvfrom(2048)
        self.sock.setblocking(False)

    def send(self, msgid, *fields):
        extra, fmt = MESSAGES[msgid]
        payload = struct.pack(fmt, *fields)
        header = struct.pack("<BBBBBBB", len(payload), 0, 0, self.seq & 0xFF, self.sysid, self.compid,
                             msgid & 0xFF) + struct.pack("<H", msgid >> 8)
        crc = crc16(bytes([extra]), crc16(header + payload))
        self._out(b"\xfd" + header + payload + struct.pack("<H", crc))
        self.seq += 1
        self.drain()

    def _out(self, frame):
        self.sock.sendto(frame, self.addr)

    def drain(self):
        """Read what the other side sent (non-blocking) into self.received."""
        self.sock.setblocking(False)
        try:
            while True:
                data = self.sock.recv(2048)
                i = 0
                while i + 12 <= len(data):
                    if data[i] != 0xFD:
                        i += 1
                        continue
                    n = data[i + 1]
                    msgid = data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16)
                    self.received.append((msgid, data[i + 5], data[i + 6], data[i + 10:i + 10 + n]))
                    i += 12 + n + (13 if data[i + 2] & 1 else 0)
        except BlockingIOError:
            pass

    def setpoint(self, q=(1.0, 0.0, 0.0, 0.0), thrust=0.5, target=(1, 1), type_mask=0x07):
        """SET_ATTITUDE_TARGET (id 82): time, q, body rates, thrust, targets, type_mask."""
        payload = struct.pack("<I4f3ffBBB", 0, *q, 0.0, 0.0, 0.0, thrust, target[0], target[1], type_mask)
        header = struct.pack("<BBBBBBB", len(payload), 0, 0, self.seq & 0xFF, self.sysid, self.compid, 82) + \
            struct.pack("<H", 0)
        crc = crc16(bytes([49]), crc16(header + payload))  # CRC_EXTRA of SET_ATTITUDE_TARGET
        self._out(b"\xfd" + header + payload + struct.pack("<H", crc))
        self.seq += 1
        self.drain()

    def positions(self):
        """The LOCAL_POSITION_NED (x, y, z, vx, vy, vz) received so far."""
        return [struct.unpack("<I6f", bytes(p[:28]).ljust(28, b"\0"))[1:] for m, _, _, p in self.received
                if m == 32]

    def heartbeat(self, custom_mode):
        self.send(0, custom_mode, 2, 3, 0x89, 4, 3)  # quadrotor, ArduPilot, armed + guided

    def state(self, t, p=(0.0, 0.0, -10.0), v=(0.0, 0.0, 0.0), angles=(0.0, 0.0), stamp=None):
        """State at the script's time t, stamped (time_boot_ms, time_usec) on the peer's own
        clock, which runs on across plays as an autopilot's boot time does (slung judges
        freshness by the stamps: a clock that went back would be a rebooted vehicle), or the
        load angles at `stamp`."""
        ms = max(1, int((time.monotonic() - self.boot) * 1000))
        self.send(32, ms, *p, *v)
        self.send(30, ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if stamp is None:
            stamp = time.monotonic() - self.boot
        self.send(250, int(stamp * 1e6), angles[0], angles[1], 0.0, b"LOAD_ANG\0\0")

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


class TcpPeer(Peer):
    """The same scripted autopilot on a TCP port that `slung fly --connect tcp:...` connects to
    (as ArduPilot SITL's serial ports), answering PARAM_REQUEST_READ from `params` (name:
    value; a name not there goes unanswered, as a firmware without it)."""

    def __init__(self, port, sysid=1, compid=1, params=None):
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(("127.0.0.1", port))
        self.server.listen(1)
        self.sock = None
        self.sysid, self.compid, self.seq = sysid, compid, 0
        self.received = []
        self.boot = time.monotonic()
        self.params = dict(params or {})
        self.buf = b""
        self.raw = []  # every frame fly sent, whole
        self.answered = 0

    def wait_for_fly(self, timeout=10.0):
        self.server.settimeout(timeout)
        self.sock, _ = self.server.accept()
        self.sock.setblocking(False)

    def _out(self, frame):
        try:
            self.sock.sendall(frame)
        except (BlockingIOError, BrokenPipeError, ConnectionResetError):
            pass

    def drain(self):
        if self.sock is None:
            return
        try:
            while True:
                chunk = self.sock.recv(65536)
                if not chunk:
                    break
                self.buf += chunk
        except (BlockingIOError, ConnectionResetError):
            pass
        requests = []
        while True:
            i = self.buf.find(b"\xfd")
            if i < 0 or len(self.buf) - i < 12:
                self.buf = self.buf[i:] if i >= 0 else b""
                break
            n = self.buf[i + 1]
            size = 12 + n + (13 if self.buf[i + 2] & 1 else 0)
            if len(self.buf) - i < size:
                self.buf = self.buf[i:]
                break
            f = self.buf[i:i + size]
            self.buf = self.buf[i + size:]
            msgid = f[7] | (f[8] << 8) | (f[9] << 16)
            self.received.append((msgid, f[5], f[6], f[10:10 + n]))
            self.raw.append(bytes(f))
            if msgid == 20:  # PARAM_REQUEST_READ: index, target system, component, id
                requests.append(bytes(f[10:10 + n]).ljust(20, b"\0")[4:20].split(b"\0")[0].decode())
        for name in requests:
            if name in self.params:
                self.answered += 1
                self.send(22, float(self.params[name]), len(self.params), 0,
                          name.encode().ljust(16, b"\0"), 9)

    def sent(self, msgid):
        """Payloads (zero-filled) of each frame of `msgid` fly sent."""
        return [bytes(p) for m, _, _, p in self.received if m == msgid]

    def close(self):
        if self.sock is not None:
            self.sock.close()
        self.server.close()


def hover(peer, t):
    peer.state(t)


assert math.isfinite(crc16(b"123456789")) and crc16(b"123456789") == 0x6F91  # the check value
