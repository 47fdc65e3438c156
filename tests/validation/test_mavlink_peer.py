#!/usr/bin/python3
"""Independent peer for slung's MAVLink codec: node-mavlink (npm) decodes what slung sends
and slung decodes what node-mavlink sends, over UDP on 127.0.0.1, field for field.
Needs MAVLINK_PEER (the C++ tool) and NODE_DIR (where node-mavlink is installed with npm)."""
import json
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from netutil import free_port  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PEER = os.environ.get("MAVLINK_PEER", "")
NODE_DIR = os.environ.get("NODE_DIR", os.path.join(HERE, "node"))
SCRIPT = os.path.join(HERE, "mavlink_peer.cjs")

# the reference messages both sides send (every value exact in float32)
EXPECT = {
    0: {"custom_mode": 4, "type": 2, "autopilot": 3, "base_mode": 81, "system_status": 4, "mavlink_version": 3},
    30: {"time_boot_ms": 1000, "roll": 0.25, "pitch": -0.5, "yaw": 1.5, "rollspeed": 0.125, "pitchspeed": -0.0625,
         "yawspeed": 2.0},
    32: {"time_boot_ms": 2000, "x": 1.5, "y": -2.25, "z": -10.0, "vx": 0.5, "vy": 0.75, "vz": -0.125},
    82: {"time_boot_ms": 3000, "q": [0.5, 0.5, 0.5, 0.5], "thrust": 0.625, "target_system": 1, "target_component": 1,
         "type_mask": 7},
    83: {"time_boot_ms": 4000, "q": [0.5, -0.5, 0.5, -0.5], "body_roll_rate": 0.25, "body_pitch_rate": 0.5,
         "body_yaw_rate": 0.75, "thrust": 0.375, "type_mask": 7},
    76: {"param": [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5], "command": 400, "target_system": 1, "target_component": 1},
    77: {"command": 400, "result": 0, "progress": 100, "result_param2": -5, "target_system": 255, "target_component": 190},
    253: {"severity": 6, "text": "slung peer test"},
    251: {"time_boot_ms": 5000, "value": 0.1875, "name": "theta_L"},
    250: {"time_usec": 123456789, "x": 0.25, "y": -0.125, "z": 0.0, "name": "LOAD_ANG"},
}




def ensure_node_mavlink():
    if not os.path.isdir(os.path.join(NODE_DIR, "node_modules", "node-mavlink")):
        os.makedirs(NODE_DIR, exist_ok=True)
        subprocess.run(["npm", "install", "--no-audit", "--no-fund", "--prefix", NODE_DIR, "node-mavlink@2.3.0"],
                       check=True, capture_output=True, timeout=300)


def node(*args, **kw):
    env = dict(os.environ, NODE_PATH=os.path.join(NODE_DIR, "node_modules"))
    return subprocess.Popen(["node", SCRIPT, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            **kw)


def collect(proc, count):
    first = json.loads(proc.stdout.readline())
    assert first.get("ready"), first
    return proc


class Peer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        ensure_node_mavlink()

    def check(self, lines, count):
        got = {}
        for line in lines:
            msg = json.loads(line)
            got[msg["msgid"]] = msg
        self.assertEqual(sorted(got), sorted(EXPECT), got)
        for msgid, fields in EXPECT.items():
            m = got[msgid]
            for key, value in fields.items():
                if key == "param" and "param1" in m:  # node-mavlink names them param1..param7
                    self.assertEqual([m[f"param{i}"] for i in range(1, 8)], value)
                else:
                    self.assertEqual(m[key], value, f"msg {msgid} field {key}")

    def test_node_decodes_what_slung_sends(self):
        port = free_port()
        receiver = node("recv", str(port), str(len(EXPECT)))
        self.assertTrue(json.loads(receiver.stdout.readline()).get("ready"))
        subprocess.run([PEER, "send", str(port)], check=True, timeout=30)
        out, err = receiver.communicate(timeout=30)
        self.assertEqual(receiver.returncode, 0, err)
        self.check(out.strip().splitlines(), len(EXPECT))

    def test_slung_decodes_what_node_sends(self):
        port = free_port()
        receiver = subprocess.Popen([PEER, "recv", str(port), str(len(EXPECT))], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
        self.assertTrue(json.loads(receiver.stdout.readline()).get("ready"))
        sender = node("send", str(port))
        sender.communicate(timeout=30)
        self.assertEqual(sender.returncode, 0)
        out, err = receiver.communicate(timeout=30)
        self.assertEqual(receiver.returncode, 0, err)
        self.check(out.strip().splitlines(), len(EXPECT))


if __name__ == "__main__":
    unittest.main(verbosity=2)
