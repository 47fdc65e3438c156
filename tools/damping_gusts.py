#!/usr/bin/python3
"""Swing damping in gusts over 20 seeds, each damping mode against `none` on the same seeds.

For each scenario and gust seed S (wind.turbulence.seed = sensors.seed = S), one
`slung compare` runs every mode on those seeds; with --tuned, the same again on the scenario
`slung tune` writes for each tuned mode. Prints Markdown tables of median / worst over the
seeds and the median over seeds of each run's ratio to `none` (docs/damping.md).

  /usr/bin/python3 tools/damping_gusts.py [--slung build/slung] [--seeds 20] [--tuned]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METRICS = [("oscillation_rms_deg", "osc RMS [deg]", 3), ("oscillation_slow_rms_deg", "its slow part [deg]", 3),
           ("swing_band_amplitude_deg", "osc at swing freq [deg]", 3),
           ("swing_peak_deg", "peak swing [deg]", 2), ("swing_residual_rms_deg", "route swing [deg]", 3),
           ("tracking_error_mean_m", "tracking err [m]", 3)]
SCENARIOS = ["step_flight", "figure8_flight", "small_quad_flight"]
MODES = ["zv+df+sigmoid", "zvd", "zv+dfm", "zvd+dfm"]
TUNED = ["zv+df+sigmoid", "zvd+dfm"]


def compare(slung, scenario, modes, seed, out):
    cmd = [slung, "compare", scenario, "--modes", ",".join(["none"] + modes), "--no-log", "--out", out,
           "--set", f"wind.turbulence.seed={seed}", "--set", f"sensors.seed={seed}"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    with open(os.path.join(out, "compare.json")) as fh:
        rows = {row["mode"]: row for row in json.load(fh)["runs"]}
    failed = [f"{m}: {r['status']}" for m, r in rows.items() if r["status"] != "completed"]
    if failed:
        sys.exit(f"{scenario} seed {seed}: runs that did not complete ({', '.join(failed)})")
    return rows


def cell(values, ratios, digits):
    med, worst = statistics.median(values), max(values)
    return f"{med:.{digits}f} / {worst:.{digits}f} ({100 * statistics.median(ratios):.0f} %)"


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slung", default=os.path.join(ROOT, "build", "slung"))
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--tuned", action="store_true", help="also the tuned scenarios of slung tune")
    a = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="slung_gusts_")
    print("| scenario | damping | " + " | ".join(m[1] for m in METRICS) + " |")
    print("|---|---|" + "---|" * len(METRICS))
    for name in SCENARIOS:
        scenario = os.path.join(ROOT, "scenarios", name + ".yaml")
        sets = [("paper's tuning", scenario, MODES)]
        if a.tuned:
            for mode in TUNED:
                out = os.path.join(work, f"tune_{name}_{mode}")
                r = subprocess.run([a.slung, "tune", scenario, "--set", f"damping.mode={mode}", "--out", out],
                                   capture_output=True, text=True)
                if r.returncode != 0:
                    sys.exit(f"tune {name} {mode}: exit {r.returncode}\n{r.stdout}{r.stderr}")
                sets.append(("tuned", os.path.join(out, "tuned.yaml"), [mode]))
        rows = {}
        for label, path, modes in sets:
            for seed in range(1, a.seeds + 1):
                runs = compare(a.slung, path, modes, seed, os.path.join(work, "cmp"))
                for mode, run in runs.items():
                    key = ("none" if mode == "none" else f"{mode} ({label})")
                    if mode == "none" and label != "paper's tuning":
                        continue
                    rows.setdefault(key, []).append((run, runs["none"]))
        for key, pairs in rows.items():
            cells = []
            for metric, _, digits in METRICS:
                values = [run[metric] for run, _ in pairs]
                ratios = [run[metric] / none[metric] for run, none in pairs]
                cells.append(cell(values, ratios, digits))
            print(f"| {name} | {key} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
