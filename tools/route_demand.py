#!/usr/bin/python3
"""The swing a route demands: for a run folder of `slung run` (with its log.csv), the RMS over the
route (from the nominal reference's departure to the end) of the horizontal acceleration of the
reference given to the controller, and of the tilt from vertical of the direction (g e_D - ddr)
that a load hanging from a pivot accelerating at ddr hangs along; next to the run's own route
swing (swing_residual_rms_deg with analysis.residual_window: route). docs/damping.md.

  /usr/bin/python3 tools/route_demand.py DIR [DIR ...]
"""
import csv
import json
import math
import os
import sys


def demand(folder, gravity=9.81):
    with open(os.path.join(folder, "log.csv")) as fh:
        rows = list(csv.DictReader(fh))
    departed = False
    n = 0
    acc_sq = tilt_sq = 0.0
    for r in rows:
        if not departed:
            speed = math.sqrt(sum(float(r[f"dr_nom_{a}_mps"]) ** 2 for a in "ned"))
            departed = speed > 0.05
        if not departed:
            continue
        an, ae, ad = (float(r[f"ddr_{a}_mps2"]) for a in "ned")
        acc_sq += an * an + ae * ae
        tilt = math.atan2(math.hypot(an, ae), gravity - ad)
        tilt_sq += tilt * tilt
        n += 1
    if n == 0:
        sys.exit(f"{folder}: the nominal reference never departs")
    with open(os.path.join(folder, "summary.json")) as fh:
        swing = json.load(fh).get("swing_residual_rms_deg")
    return math.sqrt(acc_sq / n), math.degrees(math.sqrt(tilt_sq / n)), swing


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| run | reference's horizontal acceleration RMS [m/s^2] | demanded tilt RMS [deg] | route swing RMS [deg] |")
    print("|---|---|---|---|")
    for folder in sys.argv[1:]:
        acc, tilt, swing = demand(folder)
        swing_text = "-" if swing is None else f"{swing:.3f}"
        print(f"| {folder} | {acc:.3f} | {tilt:.3f} | {swing_text} |")


if __name__ == "__main__":
    main()
