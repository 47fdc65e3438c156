#!/usr/bin/python3
"""How often the run status `unstable` (analysis.growth_factor) fires, on stable and unstable loops.

For each case and gust seed S = 1..N (wind.turbulence.seed = sensors.seed = S), `slung run`
flies the scenario for each duration and reads the status from summary.json: the rule as
slung implements it (docs/outputs.md). Cases whose loop `slung analyze` finds stable should
never read `unstable`; the others should, once the run is long enough. Prints a Markdown table
of `unstable` runs per case and duration.

  /usr/bin/python3 tools/growth_check.py [--slung build/slung] [--seeds 20] [--durations 60,120]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DF = ["damping.mode=zv+df+sigmoid"]
# (scenario, label, sets); the analysis's verdict is asked of slung analyze
CASES = [
    ("step_flight", "none", ["damping.mode=none"]),
    ("step_flight", "zv+df+sigmoid, paper's G_d 0.325", DF),
    ("step_flight", "zv+df+sigmoid, tuned (0.2, 1.24 s)", DF + ["damping.feedback_gain=0.2", "damping.feedback_delay=1.24"]),
    ("step_flight", "zvd+dfm", ["damping.mode=zvd+dfm"]),
    ("step_flight", "lqr, none", ["damping.mode=none", "controller.type=lqr", "controller.lqr.angle_deg=10"]),
    ("step_flight", "pid, zv+df+sigmoid", DF + ["controller.type=pid", "controller.pid.vel_p_xy=2"]),
    ("step_flight", "zv+df+sigmoid, G_d 0.40", DF + ["damping.feedback_gain=0.40"]),
    ("step_flight", "zv+df+sigmoid, G_d 0.43", DF + ["damping.feedback_gain=0.43"]),
    ("step_flight", "zv+df+sigmoid, G_d 0.45", DF + ["damping.feedback_gain=0.45"]),
    ("small_quad_flight", "none", ["damping.mode=none"]),
    ("small_quad_flight", "zv+df+sigmoid", DF),
    ("small_quad_flight", "zvd+dfm", ["damping.mode=zvd+dfm"]),
    ("small_quad_flight", "lqr, none", ["damping.mode=none", "controller.type=lqr", "controller.lqr.angle_deg=10"]),
    ("small_quad_flight", "pid, zv+df+sigmoid", DF + ["controller.type=pid", "controller.pid.vel_p_xy=2"]),
    ("small_quad_flight", "zv+df+sigmoid, step_flight's tuned 0.2, 1.24 s", DF + ["damping.feedback_gain=0.2", "damping.feedback_delay=1.24"]),
]


def sets_args(sets):
    out = []
    for s in sets:
        out += ["--set", s]
    return out


def analysis(slung, scenario, sets, tmp):
    out = os.path.join(tmp, "analysis")
    r = subprocess.run([slung, "analyze", scenario] + sets_args(sets) + ["--out", out], capture_output=True, text=True)
    if r.returncode == 2 and "backstepping only" in r.stdout + r.stderr:
        return "- (not backstepping)"
    if r.returncode not in (0, 5):
        sys.exit(f"slung analyze {scenario}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    with open(os.path.join(out, "analysis.json")) as fh:
        return "stable" if json.load(fh)["stable"] else "UNSTABLE"


def status(slung, scenario, sets, seed, duration, tmp):
    out = os.path.join(tmp, "run")
    cmd = [slung, "run", scenario, "--no-log", "--quiet", "--out", out] + sets_args(
        sets + [f"wind.turbulence.seed={seed}", f"sensors.seed={seed}", f"simulation.duration={duration}"])
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 5):
        sys.exit(f"{' '.join(cmd)}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    with open(os.path.join(out, "summary.json")) as fh:
        return json.load(fh)["status"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slung", default=os.path.join(ROOT, "build", "slung"))
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--durations", default="60,120")
    a = ap.parse_args()
    durations = [float(d) for d in a.durations.split(",")]
    print("| scenario | case | analyze | " + " | ".join(f"unstable in {d:g} s" for d in durations) + " |")
    print("|---|---|---|" + "---|" * len(durations))
    with tempfile.TemporaryDirectory() as tmp:
        for name, label, sets in CASES:
            scenario = os.path.join(ROOT, "scenarios", name + ".yaml")
            verdict = analysis(a.slung, scenario, sets, tmp)
            cells = []
            for d in durations:
                got = [status(a.slung, scenario, sets, s, d, tmp) for s in range(1, a.seeds + 1)]
                other = sorted({g for g in got if g not in ("completed", "unstable")})
                cells.append(f"{got.count('unstable')} of {a.seeds}" + (f" ({', '.join(other)}: {len(got) - got.count('completed') - got.count('unstable')})" if other else ""))
            print(f"| {name} | {label} | {verdict} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
