#!/usr/bin/python3
"""The architecture's promises seen from outside: every file slung writes reads back the same
in a standard YAML reader (PyYAML, duplicate keys refused) and in slung's own loader; the
effective scenario keeps auto values auto, so re-running it with another cable retunes them;
each scenario field is listed once; damping modes have one grammar; no header includes a
layer above its own."""

import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import unittest

import yaml

CLI = os.environ.get("SLUNG_CLI", "slung")
SRC = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key that appears twice in one map."""


def _no_duplicates(loader, node, deep=False):
    keys = [loader.construct_object(k, deep=deep) for k, _ in node.value]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise yaml.constructor.ConstructorError(None, None, f"duplicate keys {sorted(dup)}",
                                                node.start_mark)
    return loader.construct_mapping(node, deep)


StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _no_duplicates)


def slung(*args, check=True):
    r = subprocess.run([CLI, *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"slung {' '.join(args)} -> {r.returncode}\n{r.stdout}\n{r.stderr}")
    return r


def flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        path = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flat(v, path + "."))
        else:
            out[path] = v
    return out


class Files(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slung_arch_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_every_written_yaml_reads_back_in_pyyaml_and_in_slung(self):
        scenarios = sorted(f for f in os.listdir(os.path.join(SRC, "scenarios")) if f.endswith(".yaml"))
        self.assertGreater(len(scenarios), 5)
        for f in scenarios:
            with self.subTest(scenario=f):
                path = os.path.join(SRC, "scenarios", f)
                with open(path) as fh:
                    yaml.load(fh, Loader=StrictLoader)  # the shipped file itself
                out = os.path.join(self.tmp, f[:-5])
                slung("run", path, "--out", out, "--no-log", "--set", "simulation.duration=2")
                for written in ("scenario.yaml", "resolved.yaml"):
                    with open(os.path.join(out, written)) as fh:
                        doc = yaml.load(fh, Loader=StrictLoader)
                    self.assertIsInstance(doc, dict, written)
                with open(os.path.join(out, "scenario.yaml")) as fh:
                    effective = flat(yaml.load(fh, Loader=StrictLoader))
                # every field once, in one block per section, as `slung fields` lists them
                fields = [line.split()[0] for line in slung("fields").stdout.splitlines()]
                # a step mission is written as its step, a route as its waypoints
                unused = "mission.waypoints" if effective["mission.type"] == "step" else "mission.step"
                self.assertEqual(sorted(effective), sorted(set(fields) - {unused}))
                # slung reads its own effective scenario back to the same scenario
                again = os.path.join(self.tmp, f[:-5] + "_again")
                slung("run", os.path.join(out, "scenario.yaml"), "--out", again, "--no-log")
                with open(os.path.join(out, "scenario.yaml")) as a, \
                        open(os.path.join(again, "scenario.yaml")) as b:
                    self.assertEqual(a.read(), b.read())

    def test_the_effective_step_follows_a_changed_start(self):
        # mission.step stays a step in scenario.yaml: re-run from another start, the goal
        # moves with it
        out = os.path.join(self.tmp, "step")
        slung("run", os.path.join(SRC, "scenarios", "step.yaml"), "--out", out, "--no-log",
              "--set", "simulation.duration=1")
        again = os.path.join(self.tmp, "moved")
        slung("run", os.path.join(out, "scenario.yaml"), "--out", again, "--no-log",
              "--set", "simulation.initial.position=[5,3,-12]")
        with open(os.path.join(out, "summary.json")) as fh:
            first = json.load(fh)["final_waypoint_m"]
        with open(os.path.join(again, "summary.json")) as fh:
            moved = json.load(fh)["final_waypoint_m"]
        self.assertEqual(first, [20.0, 0.0, -10.0])
        self.assertEqual(moved, [25.0, 3.0, -12.0])

    def test_the_strict_reader_refuses_duplicate_keys(self):
        # the old effective scenario had two damping: blocks; PyYAML alone keeps the last
        text = "damping: {mode: zv}\nsimulation: {duration: 1}\ndamping: {switch_time: 2.0}\n"
        self.assertEqual(yaml.safe_load(text)["damping"], {"switch_time": 2.0})
        with self.assertRaises(yaml.constructor.ConstructorError):
            yaml.load(text, Loader=StrictLoader)

    def test_the_effective_scenario_retunes_what_was_auto(self):
        out = os.path.join(self.tmp, "damped")
        slung("run", os.path.join(SRC, "scenarios", "step_damped.yaml"), "--out", out, "--no-log",
              "--set", "simulation.duration=2")
        with open(os.path.join(out, "scenario.yaml")) as fh:
            eff = yaml.safe_load(fh)
        self.assertEqual(eff["damping"]["tuning_length"], "auto")
        self.assertEqual(eff["damping"]["frequency"], "auto")
        with open(os.path.join(out, "resolved.yaml")) as fh:
            self.assertAlmostEqual(yaml.safe_load(fh)["damping"]["tuning_length"], 4.2)
        short = os.path.join(self.tmp, "short")
        slung("run", os.path.join(out, "scenario.yaml"), "--out", short, "--no-log",
              "--set", "load.length=3.8")
        with open(os.path.join(short, "resolved.yaml")) as fh:
            res = yaml.safe_load(fh)["damping"]
        self.assertAlmostEqual(res["tuning_length"], 3.8)
        self.assertAlmostEqual(res["feedback_length"], 3.8)
        self.assertAlmostEqual(res["frequency"], math.sqrt(9.81 / 3.8), places=12)
        # and a value given stays given
        pinned = os.path.join(self.tmp, "pinned")
        slung("run", os.path.join(out, "scenario.yaml"), "--out", pinned, "--no-log",
              "--set", "load.length=3.8", "--set", "damping.tuning_length=4.2")
        with open(os.path.join(pinned, "resolved.yaml")) as fh:
            self.assertAlmostEqual(yaml.safe_load(fh)["damping"]["tuning_length"], 4.2)

    def test_fields_are_listed_once(self):
        paths = [line.split()[0] for line in slung("fields").stdout.splitlines()]
        self.assertEqual(len(paths), len(set(paths)))
        md = [line.split("|")[1].strip().strip("`") for line in
              slung("fields", "--markdown").stdout.splitlines()[2:]]
        self.assertEqual(md, paths)

    def test_one_damping_mode_grammar(self):
        # the same spellings in --set, in the scenario and in compare --modes
        a = os.path.join(self.tmp, "a")
        b = os.path.join(self.tmp, "b")
        step = os.path.join(SRC, "scenarios", "step.yaml")
        slung("run", step, "--out", a, "--no-log", "--set", "damping.mode=df+zv",
              "--set", "simulation.duration=5")
        slung("run", step, "--out", b, "--no-log", "--set", "damping.mode=zv+df",
              "--set", "simulation.duration=5")
        def summary(d):
            with open(os.path.join(d, "summary.json")) as fh:
                return json.load(fh)
        ja, jb = summary(a), summary(b)
        self.assertEqual(ja["damping_mode"], "zv+df")
        self.assertEqual(ja["swing_peak_deg"], jb["swing_peak_deg"])
        bad = slung("run", step, "--out", a, "--set", "damping.mode=zv+zvd", check=False)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("not a damping mode", bad.stderr)
        help_text = slung("compare", "--help").stdout
        for mode in ("none", "zv", "zvd+df", "ei+df+sigmoid", "df+sigmoid"):
            self.assertIn(mode, help_text)


# the layers, lowest first; a file may include its own layer and those below it
LAYERS = ["core", "model", "guidance", "shaping", "estimation", "control", "sim", "analysis",
          ("io",), ("campaign", "flight")]


def layer_rank(name):
    for i, layer in enumerate(LAYERS):
        if name == layer or (isinstance(layer, tuple) and name in layer):
            return i
    return None


class Layers(unittest.TestCase):
    def test_no_upward_include(self):
        inc = re.compile(r'#include "slung/([a-z_]+)/')
        bad, seen = [], 0
        for root in ("include/slung", "src"):
            for dirpath, _, files in os.walk(os.path.join(SRC, root)):
                own = os.path.basename(dirpath)
                if layer_rank(own) is None:
                    continue
                for f in files:
                    with open(os.path.join(dirpath, f)) as fh:
                        for m in inc.finditer(fh.read()):
                            seen += 1
                            if layer_rank(m.group(1)) is None or layer_rank(m.group(1)) > layer_rank(own):
                                bad.append(f"{root}/{own}/{f} includes slung/{m.group(1)}")
        self.assertGreater(seen, 50)
        self.assertEqual(bad, [])

    def test_the_check_can_fail(self):
        self.assertGreater(layer_rank("io"), layer_rank("sim"))
        self.assertGreater(layer_rank("flight"), layer_rank("control"))
        # guidance, shaping, estimation and control are layers of their own: the reference
        # model knows nothing of the damping, the damping nothing of the estimators, and the
        # estimators nothing of the controllers that read them
        self.assertGreater(layer_rank("shaping"), layer_rank("guidance"))
        self.assertGreater(layer_rank("estimation"), layer_rank("shaping"))
        self.assertGreater(layer_rank("control"), layer_rank("estimation"))


if __name__ == "__main__":
    unittest.main()
