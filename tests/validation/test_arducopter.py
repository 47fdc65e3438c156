#!/usr/bin/python3
"""ArduPilot's real ArduCopter with slung (issue 16), in SITL:
- ArduCopterOnSlungsPhysics: `slung physics` serves SITL's JSON interface and ArduCopter's
  own EKF, attitude controller and mixer fly slung's vehicle, its cable and load;
- Flights: `slung fly` commands ArduCopter in GUIDED over TCP, on slung's physics and on
  ArduPilot's own copter with its payload model (SIM_SlungPayload), the step and the
  figure-8, damped and not; the pilot's mode change and a pulled link;
- Pendulums: SIM_SlungPayload against slung's pendulum under ArduCopter's own step and in a
  free swing.
Needs an ArduCopter SITL binary the user built (not part of slung; docs/flight.md) named by
SLUNG_ARDUCOPTER, and ArduPilot's copter defaults (SLUNG_ARDUCOPTER_DEFAULTS, else
Tools/autotest/default_params/copter.parm of the tree the binary was built in); skipped,
saying so, without them. SLUNG_ARDUCOPTER_KEEP keeps each test's folder (flight logs,
physics.csv, what the ground station saw). The flights run in real time: about 30 min in all (1,768-1,787 s measured).
SITL binds all addresses; these tests talk to it on 127.0.0.1 only. MAVLink is written here
from the public specification (mavpeer's CRC), independently of slung's codec.

Measured with ArduPilot master 90700977c553 (2025-07-21, V4.7.0-dev), SITL at 5x: armed in
GUIDED about 9 s of wall time after the start; a 5 m take-off; the vehicle holds
-4.99 m (-4.991 .. -4.989) in LOCAL_POSITION_NED, its thrust the weight to 0.6 %. Then
ArduCopter's own 20 m GUIDED position step: see the test's printout and docs/flight.md."""
import csv
import json
import math
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ardupilot_gcs import Gcs, Link, payload_swing  # noqa: E402
import threading  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLUNG = os.environ.get("SLUNG_CLI", os.path.join(ROOT, "build", "slung"))
ARDUCOPTER = os.environ.get("SLUNG_ARDUCOPTER", "")
INSTANCE = 7  # SITL -I: TCP 5760 + 10 I, JSON physics 9002 + 10 I
# the flights: instance 0, where they were measured
FLY_INSTANCE = 0

def defaults_file():
    d = os.environ.get("SLUNG_ARDUCOPTER_DEFAULTS")
    if d:
        return d
    tree = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(ARDUCOPTER)))))
    return os.path.join(tree, "Tools", "autotest", "default_params", "copter.parm")


class SitlTest(unittest.TestCase):
    """Ends the processes a test started (SITL exits with its parent; physics and fly do not)
    and removes its folder, unless SLUNG_ARDUCOPTER_KEEP is set (then it says where it is)."""

    def tearDown(self):
        for p in reversed(self.procs):
            p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        if os.environ.get("SLUNG_ARDUCOPTER_KEEP"):
            print("kept", self.tmp)
        else:
            shutil.rmtree(self.tmp, ignore_errors=True)


@unittest.skipUnless(ARDUCOPTER and os.access(ARDUCOPTER, os.X_OK),
                     "SLUNG_ARDUCOPTER does not name an ArduCopter SITL binary: the real autopilot is not tested")
class ArduCopterOnSlungsPhysics(SitlTest):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_arducopter_")
        with open(os.path.join(self.tmp, "slung.parm"), "w") as fh:
            fh.write("FRAME_CLASS 1\nFRAME_TYPE 1\n")  # a quad X, the rotors slung models
        self.procs = []

    def test_arducopter_takes_off_holds_5_m_and_steps_20_m_on_slungs_vehicle(self):
        physics = subprocess.Popen([SLUNG, "physics", os.path.join(ROOT, "scenarios", "step.yaml"),
                                    "--listen", f"udp:127.0.0.1:{9002 + 10 * INSTANCE}", "--idle-timeout", "5",
                                    "--out", self.tmp], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.procs.append(physics)
        sitl = subprocess.Popen([ARDUCOPTER, "--model", "JSON:127.0.0.1", "--speedup", "5", "-I", str(INSTANCE),
                                 "--defaults", defaults_file() + "," + os.path.join(self.tmp, "slung.parm")],
                                cwd=self.tmp, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.procs.append(sitl)
        link = Link(5760 + 10 * INSTANCE)
        armed = guided = False
        texts = []
        deadline = time.monotonic() + 90
        while not armed and time.monotonic() < deadline:
            link.send(0, 0, 6, 8, 0, 0, 3)  # a ground station's heartbeat
            if not guided:
                link.command(176, 1, 4)  # MAV_CMD_DO_SET_MODE: GUIDED
            else:
                link.command(400, 1)  # MAV_CMD_COMPONENT_ARM_DISARM
            for msgid, sysid, _, f in link.messages(0.5):
                if msgid == 253:
                    texts.append(f[1].split(b"\0")[0].decode(errors="replace"))
                if msgid == 0 and sysid == 1:
                    guided = f[0] == 4
                    armed = guided and bool(f[3] & 128)
                    if armed:
                        break
        self.assertTrue(armed, texts[-10:])
        link.command(22, 0, 0, 0, 0, 0, 0, 5.0)  # MAV_CMD_NAV_TAKEOFF to 5 m
        z = []
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            link.send(0, 0, 6, 8, 0, 0, 3)
            if not z:  # MAV_CMD_SET_MESSAGE_INTERVAL: LOCAL_POSITION_NED at 10 Hz, until it comes
                link.command(511, 32, 1e5)
            for msgid, sysid, _, f in link.messages(0.5):
                if msgid == 32 and sysid == 1:
                    z.append(f[3])
        print("\nLOCAL_POSITION_NED z over the last 10 s: %.3f .. %.3f m" % (min(z[-100:]), max(z[-100:])))
        self.assertGreater(len(z), 200)
        for v in z[-100:]:  # the last 10 s (wall) at 10 Hz: holding the take-off height
            self.assertAlmostEqual(v, -5.0, delta=0.3)
        # ArduCopter's own GUIDED position step (its position controller, not slung's), 20 m
        # north: the load swings, at the pendulum's period, and the swing decays
        t_step = time.monotonic()
        link.send(84, 0, 20.0, 0.0, -5.0, 0, 0, 0, 0, 0, 0, 0, 0, 0x0DF8, 1, 1, 1)
        while time.monotonic() < t_step + 30:
            link.send(0, 0, 6, 8, 0, 0, 3)
            for _ in link.messages(0.5):
                pass
        sitl.terminate()
        sitl.wait(timeout=10)
        out, _ = physics.communicate(timeout=30)  # ends 5 s after the last servo packet
        self.assertIn("lifted off its launch support", out)
        with open(os.path.join(self.tmp, "physics.csv")) as fh:
            rows = list(csv.DictReader(fh))
        t = [float(r["t_s"]) for r in rows]
        north = [float(r["p_n_m"]) for r in rows]
        theta = [float(r["theta_L_rad"]) for r in rows]
        start = next(i for i, x in enumerate(north) if x > 1.0)
        arrived = next(i for i in range(start, len(t)) if north[i] > 19.0)
        peak = max(abs(x) for x in theta[start:]) * 57.29578
        crossings = [t[i] for i in range(arrived + 1, len(t)) if theta[i - 1] < 0.0 <= theta[i]]
        period = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
        print("step: north 1 -> 19 m in %.2f s, swing peak %.1f deg, period %.3f s over %d swings, final "
              "north %.2f m" % (t[arrived] - t[start], peak, period, len(crossings) - 1, north[-1]))
        self.assertAlmostEqual(north[-1], 20.0, delta=0.5)
        self.assertGreater(peak, 5.0)
        # the pendulum's: between the free UAV's 3.92 s and the fixed pivot's 4.11 s, give or take
        # the position loop's coupling (measured in three runs: 4.140 s over 34 swings, 4.082 s
        # over 35, 4.226 s over 34)
        self.assertGreater(len(crossings), 10)
        self.assertTrue(3.8 < period < 4.4, period)
        hover = rows[:start][-250:]  # the last 5 s of simulated time before the step
        thrust = sum(sum(float(r[f"thrust_{i}_N"]) for i in range(1, 5)) for r in hover) / len(hover)
        print("thrust at hover %.3f N against the weight %.3f N" % (thrust, 2.75 * 9.81))
        self.assertAlmostEqual(thrust, 2.75 * 9.81, delta=0.02 * 2.75 * 9.81)


SKIP = "SLUNG_ARDUCOPTER does not name an ArduCopter SITL binary: the real autopilot is not tested"
HAVE_SITL = bool(ARDUCOPTER and os.access(ARDUCOPTER, os.X_OK))
# both set-ups: thrust as thrust (GUID_OPTIONS bit 3), no angle boost (slung's mapping has the
# tilt already); fly --read-params refuses without them
COMMON_PARM = "GUID_OPTIONS 8\nATC_ANGLE_BOOST 0\n"
# ArduPilot's own copter with its payload model: 1 kg on 5 m; the payload finds the ground
# through the vehicle's terrain data (served by the test's ground station)
PAYLOAD_PARM = "SIM_SLUP_ENABLE 1\nSIM_SLUP_WEIGHT 1\nSIM_SLUP_LINELEN 5\nTERRAIN_ENABLE 1\n"


class Relay:
    """A TCP relay between fly and SITL's port, to pull the link: close() cuts both ends."""

    def __init__(self, target):
        self.server = socket.socket()
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(1)
        self.port = self.server.getsockname()[1]
        self.target, self.socks, self.open = target, [], True
        threading.Thread(target=self.accept, daemon=True).start()

    def accept(self):
        a, _ = self.server.accept()
        b = socket.create_connection(("127.0.0.1", self.target), timeout=60)
        self.socks = [a, b]
        for x, y in ((a, b), (b, a)):
            threading.Thread(target=self.pipe, args=(x, y), daemon=True).start()

    def pipe(self, x, y):
        try:
            while self.open:
                data = x.recv(65536)
                if not data:
                    break
                y.sendall(data)
        except OSError:
            pass

    def close(self):
        self.open = False
        for sock in self.socks + [self.server]:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            sock.close()


def oscillation_deg(t, phi, theta, t0, t1):
    """RMS of the swing about its mean over [t0, t1] (both angles) [deg]"""
    idx = [i for i, x in enumerate(t) if t0 <= x <= t1]
    out = 0.0
    for a in (phi, theta):
        m = sum(a[i] for i in idx) / len(idx)
        out += sum((a[i] - m) ** 2 for i in idx) / len(idx)
    return math.degrees(math.sqrt(out))


def departure(t, p, start, metres=5.0):
    """the first time p (N, E, D) is `metres` from `start`"""
    for x, q in zip(t, p):
        if math.dist(q, start) > metres:
            return x
    return None


@unittest.skipUnless(HAVE_SITL, SKIP)
class Flights(SitlTest):
    """slung fly commanding the real ArduCopter in GUIDED over SITL's TCP port 5760, as a user
    would: --sitl-takeoff 5 (mode, arm, take-off, a 10 s settle measuring the hover throttle),
    --start-here, --read-params. The test is the ground station on SITL's second port (5762):
    heartbeats, terrain data, and the pilot's mode change. Instance 0 (ArduPilot's payload
    model connects to 5763, the third port of instance 0 only)."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_arducopter_fly_")
        self.procs = []

    def flight(self, name, setup, scenario, mode, *extra, pilot=None, cut=None, after=0.0):
        """One flight. setup "slung": SITL on `slung physics` serving `scenario`; "ardupilot":
        SITL's own copter with SIM_SlungPayload. pilot(link) is called once when the vehicle
        is 5 m into the mission; cut: the fly <-> SITL link runs through a relay that closes
        then. `after` [s]: the ground station records that long after fly exits."""
        work = os.path.join(self.tmp, name)
        os.makedirs(work)
        parm = os.path.join(work, "slung.parm")
        with open(parm, "w") as fh:
            fh.write(COMMON_PARM + ("FRAME_CLASS 1\nFRAME_TYPE 1\n" if setup == "slung" else PAYLOAD_PARM))
            if cut is not None:
                fh.write("FS_GCS_ENABLE 1\n")  # ArduPilot's GCS failsafe: RTL (slung is its GCS, 255)
        if setup == "slung":
            physics = subprocess.Popen([SLUNG, "physics", scenario, "--listen", "udp:127.0.0.1:9002", "--idle-timeout",
                                        "5", "--out", work], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.procs.append(physics)
            model = ["--model", "JSON:127.0.0.1"]
        else:
            physics = None
            model = ["--model", "quad"]
        sitl = subprocess.Popen([ARDUCOPTER, *model, "-I", "0", "--defaults", defaults_file() + "," + parm], cwd=work,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.procs.append(sitl)
        port = 5760
        relay = None
        if cut is not None:
            relay = Relay(5760)
            port = relay.port
        out = os.path.join(work, "fly")
        fly = subprocess.Popen([SLUNG, "fly", scenario, "--connect", f"tcp:127.0.0.1:{port}", "--sitl-takeoff", "5",
                                "--start-here", "--read-params", "--out", out, "--quiet", "--set",
                                f"damping.mode={mode}", *extra], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
        self.procs.append(fly)
        time.sleep(1.0)
        gcs = Gcs(5762)
        gcs.start()
        start = None
        acted = False
        while fly.poll() is None:
            time.sleep(0.1)
            if (pilot or cut) and not acted and gcs.local:
                here = gcs.local[-1][1][1:4]
                if start is None and abs(gcs.local[-1][1][6]) < 0.05 and here[2] < -4.5:
                    start = here  # hovering at the take-off height
                if start is not None and math.dist(here, start) > 5.0:
                    acted = True
                    self.acted_at = (time.monotonic(), here)
                    if pilot:
                        pilot(gcs.link)
                    if cut is not None:
                        relay.close()
        text = fly.stdout.read()
        time.sleep(after)
        gcs.stop()
        sitl.terminate()
        sitl.wait(timeout=10)
        if physics is not None:
            physics.communicate(timeout=30)
        res = {"rc": fly.returncode, "text": text, "gcs": gcs, "work": work}
        with open(os.path.join(work, "gcs.json"), "w") as fh:  # what the ground station saw
            json.dump({"heartbeats": gcs.heartbeats, "local": gcs.local, "global": gcs.glob,
                       "payload": gcs.payload, "texts": gcs.texts}, fh)
        with open(os.path.join(out, "fly.json")) as fh:
            res["fly"] = json.load(fh)
        if os.path.exists(os.path.join(out, "summary.json")):
            with open(os.path.join(out, "summary.json")) as fh:
                res["summary"] = json.load(fh)
            with open(os.path.join(out, "log.csv")) as fh:
                rows = list(csv.DictReader(fh))
            res["log"] = {k: [float(r[k]) for r in rows] for k in ("t_s", "p_n_m", "p_e_m", "p_d_m")}
        res["truth"] = self.truth(setup, work, res)
        return res

    def truth(self, setup, work, res):
        """(t [s] on the flight's clock, phi_L, theta_L [rad]) of the simulated load: slung
        physics' own state, or ArduPilot's payload against the vehicle (GLOBAL_POSITION_INT
        at 10 and 50 Hz). The clocks are matched where the vehicle first goes 5 m sideways
        from where it took off (it climbs straight up to 5 m first), in the flight's log and
        in the truth; the vehicle moves at 2-4 m/s there and drifts under 0.5 m in the climb,
        so the match is good to about 0.2 s."""
        log = res.get("log")
        if log is None:
            return None

        def sideways(t, p, climbed=False):
            """the first time p (north, east, up) is 5 m sideways from its reference: the
            first sample, or (climbed) the first one 4 m above the first valid sample"""
            ref = p[0]
            if climbed:
                ref = next((q for q in p if q[2] - p[0][2] > 4.0), None)
                if ref is None:
                    return None
            for x, q in zip(t, p):
                if q[2] - p[0][2] > 4.0 or not climbed:
                    if math.hypot(q[0] - ref[0], q[1] - ref[1]) > 5.0:
                        return x
            return None

        t_log = sideways(log["t_s"], [(n, e, -d) for n, e, d in zip(log["p_n_m"], log["p_e_m"], log["p_d_m"])])
        if setup == "slung":
            with open(os.path.join(work, "physics.csv")) as fh:
                rows = list(csv.DictReader(fh))
            t = [float(r["t_s"]) for r in rows]
            t_truth = sideways(t, [(float(r["p_n_m"]), float(r["p_e_m"]), -float(r["p_d_m"])) for r in rows], True)
            phi = [float(r["phi_L_rad"]) for r in rows]
            theta = [float(r["theta_L_rad"]) for r in rows]
        else:
            # the vehicle's fixes once it has one (lat, lon 0 before the GPS is used)
            fixes = sorted(f for _, f in res["gcs"].glob if f[1] != 0 or f[2] != 0)
            lat0 = math.radians(1e-7 * fixes[0][1])
            t_truth = sideways([f[0] / 1000.0 for f in fixes],
                               [(math.radians(1e-7 * (f[1] - fixes[0][1])) * 6378137.0,
                                 math.radians(1e-7 * (f[2] - fixes[0][2])) * 6378137.0 * math.cos(lat0),
                                 f[4] / 1000.0) for f in fixes], True)
            sw = payload_swing(res["gcs"].glob, res["gcs"].payload)
            t, phi, theta = [x[0] for x in sw], [x[1] for x in sw], [x[2] for x in sw]
        if t_log is None or t_truth is None:
            return None
        return [x - (t_truth - t_log) for x in t], phi, theta

    def report(self, name, res, t0, t1):
        s = res["summary"]
        tt = res["truth"]
        osc = oscillation_deg(*tt, t0, t1) if tt else float("nan")
        peak = max(math.degrees(math.hypot(a, b)) for x, a, b in zip(*tt) if 0 <= x <= t1) if tt else float("nan")
        print("%s: %s, tracking mean %.4f m, max %.3f m; load truth: oscillation %.3f deg (t %g..%g s), peak %.2f deg;"
              " on fly's load angles: oscillation %.3f deg, swing rms %.3f deg; hover thrust flown %.3f"
              % (name, res["fly"]["stop_reason"], s["tracking_error_mean_m"], s["tracking_error_max_m"], osc, t0, t1,
                 peak, s["oscillation_rms_deg"], s["swing_rms_deg"], res["fly"]["takeoff"]["hover_thrust_flown"]))
        return osc, peak

    def in_process(self, scenario, *sets):
        ref = os.path.join(self.tmp, "ref_" + "_".join(x.replace("=", "-") for x in sets))
        subprocess.run([SLUNG, "run", scenario, "--set", "plant.type=attitude_loop", *sum((["--set", x] for x in sets), []),
                        "--no-log", "--out", ref], check=True, capture_output=True)
        with open(os.path.join(ref, "summary.json")) as fh:
            return json.load(fh)

    def assert_completed(self, res):
        self.assertEqual(res["rc"], 0, res["text"])
        self.assertEqual(res["summary"]["status"], "completed")
        self.assertEqual(res["fly"]["on_stop"]["sent"], "position hold (SET_POSITION_TARGET_LOCAL_NED)")

    # ---- on slung's physics (SITL --model JSON) ----------------------------------------

    def test_the_step_on_slungs_physics_damped_and_undamped(self):
        """the issue's targets: completed with no safety stop; tracking within 2x slung run's
        mean error with the attitude-loop plant; the oscillation about the mean cut >= 60 %"""
        step = os.path.join(ROOT, "scenarios", "step.yaml")
        res = {m: self.flight("step_" + m, "slung", step, m, "--set", "estimator.type=imu", after=8.0)
               for m in ("zv+df+sigmoid", "none")}
        inproc = self.in_process(step, "estimator.type=imu", "damping.mode=zv+df+sigmoid")
        # after fly's hold: ArduCopter stays in GUIDED and holds where fly left it
        for m, r in res.items():
            held = r["fly"]["on_stop"]["position_m"]
            t_end = r["gcs"].heartbeats[-1][0] - 8.0
            after = [f for t, f in r["gcs"].local if t > t_end + 1.0]
            modes = {f[0] for t, f in r["gcs"].heartbeats if t > t_end + 1.0}
            drift = max(math.dist(f[1:4], held) for f in after)
            print("%s: after the hold, ArduCopter in mode %s, at most %.2f m from it over %d samples"
                  % (m, modes, drift, len(after)))
            self.assertEqual(modes, {4})
            self.assertLess(drift, 1.0)
        print()
        osc = {m: self.report("slung physics, step, " + m, r, 30.0, 60.0)[0] for m, r in res.items()}
        print("slung run (attitude loop): tracking mean %.4f m; ratio %.2f; oscillation cut %.1f %%"
              % (inproc["tracking_error_mean_m"],
                 res["zv+df+sigmoid"]["summary"]["tracking_error_mean_m"] / inproc["tracking_error_mean_m"],
                 100 * (1 - osc["zv+df+sigmoid"] / osc["none"])))
        for r in res.values():
            self.assert_completed(r)
        self.assertLess(res["zv+df+sigmoid"]["summary"]["tracking_error_mean_m"], 2.0 * inproc["tracking_error_mean_m"])
        self.assertLess(osc["zv+df+sigmoid"], 0.4 * osc["none"])

    def test_the_figure8_on_slungs_physics_damped_and_undamped(self):
        f8 = os.path.join(ROOT, "scenarios", "figure8_flight.yaml")
        res = {m: self.flight("f8_" + m, "slung", f8, m, "--set", "estimator.type=imu")
               for m in ("zv+df+sigmoid", "none")}
        inproc = self.in_process(f8, "estimator.type=imu", "damping.mode=zv+df+sigmoid")
        print()
        osc = {m: self.report("slung physics, figure-8, " + m, r, 20.0, 120.0)[0] for m, r in res.items()}
        print("slung run (attitude loop): tracking mean %.4f m, swing rms %.3f deg"
              % (inproc["tracking_error_mean_m"], inproc["swing_rms_deg"]))
        for r in res.values():
            self.assert_completed(r)
        self.assertLess(osc["zv+df+sigmoid"], osc["none"])

    def test_a_mode_change_by_the_pilot_stops_slung_and_arducopter_brakes(self):
        step = os.path.join(ROOT, "scenarios", "step.yaml")
        res = self.flight("pilot", "slung", step, "zv+df+sigmoid", "--set", "estimator.type=imu",
                          pilot=lambda link: link.command(176, 1, 17), after=10.0)  # BRAKE
        t_cmd, where = self.acted_at
        after = [(t, f) for t, f in res["gcs"].local if t > t_cmd + 5.0]
        modes = [f[0] for t, f in res["gcs"].heartbeats if t > t_cmd + 1.0]
        drift = max(math.dist(f[1:4], after[0][1][1:4]) for _, f in after)
        # BRAKE, not LOITER: LOITER follows the pilot's sticks, and SITL's throttle stick rests
        # low (seen: a 2.5 m/s descent in LOITER); BRAKE holds position and height by itself
        print("\npilot: BRAKE 5 m into the step; fly: %s at %.2f s, sent on the stop: %s; ArduCopter then in mode %s,"
              " drifting %.2f m over the next %.1f s"
              % (res["fly"]["stop_reason"], res["fly"]["stopped_at_s"], res["fly"]["on_stop"]["sent"], set(modes),
                 drift, after[-1][0] - after[0][0]))
        self.assertEqual(res["rc"], 4, res["text"])
        self.assertIn("mode change", res["fly"]["stop_reason"])
        self.assertEqual(res["fly"]["on_stop"]["sent"], "nothing")
        self.assertEqual(set(modes), {17})  # the pilot's BRAKE holds, not slung
        self.assertLess(drift, 3.0)

    def test_a_pulled_link_stops_slung_and_arducopters_failsafe_takes_over(self):
        step = os.path.join(ROOT, "scenarios", "step.yaml")
        res = self.flight("cut", "slung", step, "zv+df+sigmoid", "--set", "estimator.type=imu", cut=True, after=15.0)
        t_cut, _ = self.acted_at
        modes = [(t - t_cut, f[0]) for t, f in res["gcs"].heartbeats if t > t_cut]
        rtl = next((t for t, m in modes if m == 6), None)
        z = [f[3] for t, f in res["gcs"].local if t > t_cut]
        print("\npulled link 5 m into the step: fly %s at %.2f s (sent on the stop: %s); ArduCopter RTL after %s s;"
              " lowest point %.2f m up" % (res["fly"]["stop_reason"], res["fly"]["stopped_at_s"],
                                           res["fly"]["on_stop"]["sent"], rtl, -max(z)))
        self.assertEqual(res["rc"], 4, res["text"])
        self.assertIn("link lost", res["fly"]["stop_reason"])
        self.assertEqual(res["fly"]["on_stop"]["sent"], "nothing")
        self.assertIsNotNone(rtl)  # FS_GCS_ENABLE 1: slung was the ground station it lost
        self.assertLess(rtl, 10.0)
        self.assertLess(max(z), -3.0)  # still flying, well above the ground

    # ---- on ArduPilot's own copter and payload model (SIM_SlungPayload) ------------------

    def test_the_step_with_arducopters_payload_model(self):
        sc = os.path.join(ROOT, "scenarios", "sitl_payload_step.yaml")
        res = {"zv+df+sigmoid": self.flight("ap_step_d", "ardupilot", sc, "zv+df+sigmoid", "--payload-sysid", "2"),
               "none": self.flight("ap_step_n", "ardupilot", sc, "none", "--payload-sysid", "2"),
               "zv+df+sigmoid, imu": self.flight("ap_step_i", "ardupilot", sc, "zv+df+sigmoid", "--set",
                                                 "estimator.type=imu")}
        inproc = self.in_process(sc, "damping.mode=zv+df+sigmoid")
        print()
        osc = {m: self.report("ArduPilot payload, step, " + m, r, 30.0, 60.0)[0] for m, r in res.items()}
        print("slung run (attitude loop): tracking mean %.4f m" % inproc["tracking_error_mean_m"])
        for r in res.values():
            self.assert_completed(r)
        self.assertGreater(res["zv+df+sigmoid"]["fly"]["payload"]["fixes"], 500)
        self.assertLess(osc["zv+df+sigmoid"], 0.4 * osc["none"])
        self.assertLess(osc["zv+df+sigmoid, imu"], 0.4 * osc["none"])

    def test_the_figure8_with_arducopters_payload_model(self):
        sc = os.path.join(ROOT, "scenarios", "sitl_payload_figure8.yaml")
        res = {m: self.flight("ap_f8_" + m, "ardupilot", sc, m, "--payload-sysid", "2")
               for m in ("zv+df+sigmoid", "none")}
        print()
        osc = {m: self.report("ArduPilot payload, figure-8, " + m, r, 10.0, 110.0)[0] for m, r in res.items()}
        for r in res.values():
            self.assert_completed(r)
        self.assertLess(osc["zv+df+sigmoid"], osc["none"])


def swing_after(t, theta, phi, t_from, span=40.0):
    """period [s] (mean of theta's zero up-crossings), amplitude ratio per cycle (geometric
    mean of successive peaks of the swing angle) and the first peak [deg] over [t_from,
    t_from + span]"""
    idx = [i for i, x in enumerate(t) if t_from <= x <= t_from + span]
    tt = [t[i] for i in idx]
    th = [theta[i] for i in idx]
    up = []
    for i in range(1, len(tt)):
        if th[i - 1] < 0.0 <= th[i]:  # interpolated crossing
            up.append(tt[i - 1] + (tt[i] - tt[i - 1]) * (-th[i - 1]) / (th[i] - th[i - 1]))
    peaks = []
    for a, b in zip(up, up[1:]):
        seg = [abs(math.degrees(math.hypot(theta[i], phi[i]))) for i in idx if a <= t[i] < b]
        if seg:
            peaks.append(max(seg))
    period = (up[-1] - up[0]) / (len(up) - 1) if len(up) > 1 else float("nan")
    ratio = (peaks[-1] / peaks[0]) ** (1.0 / (len(peaks) - 1)) if len(peaks) > 1 and peaks[0] > 0 else float("nan")
    return period, ratio, peaks[0] if peaks else float("nan"), len(up) - 1


@unittest.skipUnless(HAVE_SITL, SKIP)
class Pendulums(SitlTest):
    """ArduPilot's SIM_SlungPayload against slung's pendulum (eqs. (12)-(19)) on the same
    vehicle mass and cable: SITL's own 3.0 kg copter with 1 kg on 5 m, and `slung physics`
    serving sitl_payload_step.yaml (3.0 kg, 1 kg, 5 m, no joint damping, the payload's drag
    Cd A = 0.07 m^2; slung's rotors and inertia, not SITL's frame). ArduCopter flies both,
    the test its ground station (system 255, so that its RC override counts), at SITL
    speed-up 3: GUIDED, arm, a 5 m take-off, 20 s of hover, ArduCopter's own 20 m position
    step north and 30 s of its position hold (the swing under its position loop), then a
    step back and, on arrival, ALT_HOLD with the sticks centred (RC override): the vehicle
    level but free to move, the swing free (40 s)."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_pendulums_")
        self.procs = []

    def wait_for(self, gcs, cond, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if gcs.local and cond(gcs.local[-1][1]):
                return time.monotonic()
            time.sleep(0.02)
        self.fail("timed out")

    def pendulum(self, setup, *physics_sets):
        work = os.path.join(self.tmp, setup + ("_" + str(len(physics_sets)) if physics_sets else ""))
        os.makedirs(work)
        parm = os.path.join(work, "p.parm")
        with open(parm, "w") as fh:
            fh.write(COMMON_PARM + ("FRAME_CLASS 1\nFRAME_TYPE 1\n" if setup == "slung" else PAYLOAD_PARM))
        physics = None
        if setup == "slung":
            physics = subprocess.Popen([SLUNG, "physics", os.path.join(ROOT, "scenarios", "sitl_payload_step.yaml"),
                                        "--listen", "udp:127.0.0.1:9002", "--idle-timeout", "5", "--out", work,
                                        *physics_sets], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.procs.append(physics)
        sitl = subprocess.Popen([ARDUCOPTER, "--model", "JSON:127.0.0.1" if setup == "slung" else "quad", "--speedup",
                                 "3", "-I", "0", "--defaults", defaults_file() + "," + parm], cwd=work,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.procs.append(sitl)
        gcs = Gcs(5760, sysid=255)
        gcs.start()
        link = gcs.link
        deadline = time.monotonic() + 120
        armed = False
        while not armed and time.monotonic() < deadline:
            link.command(176, 1, 4) if gcs.mode_now() != 4 else link.command(400, 1)
            time.sleep(1.0)
            armed = bool(gcs.heartbeats) and gcs.heartbeats[-1][1][0] == 4 and bool(gcs.heartbeats[-1][1][3] & 128)
        self.assertTrue(armed)
        link.command(22, 0, 0, 0, 0, 0, 0, 5.0)
        self.wait_for(gcs, lambda f: f[3] < -4.8, 60)
        time.sleep(20.0 / 3)
        x0 = gcs.local[-1][1][1:4]
        link.send(84, 0, x0[0] + 20.0, x0[1], x0[2], 0, 0, 0, 0, 0, 0, 0, 0, 0x0DF8, 1, 1, 1)
        arrive1 = self.wait_for(gcs, lambda f: f[1] > x0[0] + 19.0, 60)
        time.sleep(30.0 / 3)
        link.send(84, 0, x0[0], x0[1], x0[2], 0, 0, 0, 0, 0, 0, 0, 0, 0x0DF8, 1, 1, 1)
        arrive2 = self.wait_for(gcs, lambda f: f[1] < x0[0] + 1.0, 60)
        gcs.rc = (1500, 1500, 1500, 1500)
        link.command(176, 1, 2)  # ALT_HOLD
        time.sleep(40.0 / 3)
        modes = {f[0] for t, f in gcs.heartbeats if t > arrive2 + 1.0}
        gcs.stop()
        sitl.terminate()
        sitl.wait(timeout=10)
        z = [f[3] for t, f in gcs.local if t > arrive2]
        # the arrivals on the truth's clock, by the stamp of the vehicle's fix that came then
        stamp = lambda wall: next(f for tw, f in gcs.glob if tw >= wall)[0] / 1000.0  # noqa: E731
        if setup == "slung":
            physics.communicate(timeout=30)
            with open(os.path.join(work, "physics.csv")) as fh:
                rows = list(csv.DictReader(fh))
            t = [float(r["t_s"]) for r in rows]
            phi = [float(r["phi_L_rad"]) for r in rows]
            theta = [float(r["theta_L_rad"]) for r in rows]
            north = [float(r["p_n_m"]) for r in rows]
            # physics' clock against the fixes': the first step's arrival in both
            k = next(i for i in range(len(t)) if north[i] > north[0] + 19.0)
            shift = t[k] - stamp(arrive1)
        else:
            sw = payload_swing(gcs.glob, gcs.payload)
            t, phi, theta = [x[0] for x in sw], [x[1] for x in sw], [x[2] for x in sw]
            shift = 0.0
            d = [x[3] for x in sw if x[0] > stamp(arrive1)]
            self.line = (min(d), max(d))
        held = swing_after(t, theta, phi, stamp(arrive1) + shift, 28.0)
        free = swing_after(t, theta, phi, stamp(arrive2) + shift + 1.0, 38.0)
        return held, free, modes, max(z) - min(z)

    def test_the_two_pendulums_under_arducopters_position_hold_and_free(self):
        L, g, mc, ml = 5.0, 9.81, 3.0, 1.0
        fixed = 2 * math.pi * math.sqrt(L / g)
        free_uav = 2 * math.pi * math.sqrt(L * mc / ((mc + ml) * g))
        res = {s: self.pendulum(s) for s in ("slung", "ardupilot")}
        # and slung's without the payload's drag: what is left of the free swing's decay
        res["slung, no load drag"] = self.pendulum("slung", "--set", "wind.load_drag_area=0")
        print("\nfixed pivot %.3f s, free vehicle %.3f s (small angles)" % (fixed, free_uav))
        for s, (held, free, modes, dz) in res.items():
            for what, (period, ratio, peak, n) in (("after the step, ArduCopter holding", held),
                                                   ("free (ALT_HOLD, level)", free)):
                print("%s, %s: period %.3f s over %d swings, amplitude x%.4f per cycle (energy %+.2f %% per cycle), "
                      "first peak %.2f deg" % (s, what, period, n, ratio, 100 * (ratio ** 2 - 1), peak))
            print("%s: modes in the free swing %s, height kept within %.2f m" % (s, modes, dz))
        print("ArduPilot's line length after the first arrival: %.3f .. %.3f m (5 m set)" % self.line)
        for s, (held, free, modes, dz) in res.items():
            self.assertEqual(modes, {2}, s)
            self.assertGreater(held[3], 3, s)
            self.assertGreater(free[3], 4, s)
        # the free swing of both is the free vehicle's pendulum, within 2 % (measured: 3.893 s
        # and 3.899 s against 3.885 s; without drag, at 25 deg, 3.939 s), and the two models
        # agree on it within 1 % and on its decay within 0.05 per cycle (measured x0.831 and
        # x0.848); the payload's drag is most of that decay (without it x0.940, what
        # ArduCopter's own loop takes; slung's pendulum alone keeps its energy: the unit test
        # Rotors.WithTheMotorsOffTheEnergyIsKept)
        for s in res:
            self.assertAlmostEqual(res[s][1][0], free_uav, delta=0.02 * free_uav)
        self.assertAlmostEqual(res["slung"][1][0], res["ardupilot"][1][0], delta=0.01 * free_uav)
        self.assertAlmostEqual(res["slung"][1][1], res["ardupilot"][1][1], delta=0.05)
        self.assertGreater(res["slung, no load drag"][1][1], res["slung"][1][1] + 0.05)


if __name__ == "__main__":
    unittest.main(verbosity=2)
