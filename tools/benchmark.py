#!/usr/bin/python3
"""The controller benchmark of docs/benchmarks.md, end to end.

    tools/benchmark.py [--slung build/slung] [--out results/benchmark] [--update-doc docs/benchmarks.md]

1. Tunes each baseline by the same procedure: one parameter over a grid, on the three
   as-flown scenarios (step_flight, figure8_flight, small_quad_flight, damping none),
   choosing the value with the least cost J = sum over them of (nom_err_m / 0.1 m +
   osc_rms / 1 deg); a run that does not complete costs infinity.
2. Runs every case with `slung compare --controllers ... --modes none,zv,zv+df+sigmoid`,
   the baselines at their tuned values.
   and the paper's controller in each of the seven damping modes on the as-flown cases.
3. Runs the gust campaigns with `slung sweep` (20 gust seeds per controller and mode, on
   step_flight and figure8_flight).
4. Writes the tables as Markdown (OUT/tables.md, and between the markers of
   --update-doc), and the comparison figure of step_flight (slung plot).
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

CONTROLLERS = ["backstepping", "pid", "ardupilot_slung", "geometric", "lqr"]
MODES = "none,zv,zv+df+sigmoid"
TUNING = {  # the one parameter each baseline is tuned by, and its grid
    "pid": ("controller.pid.vel_p_xy", [1.0, 1.5, 2.0, 3.0, 4.0]),
    "ardupilot_slung": ("controller.ardupilot_slung.vel_p", [0.05, 0.1, 0.2, 0.3, 0.5]),
    "geometric": ("controller.geometric.cable_frequency", [1.5, 2.0, 3.0, 4.0, 6.0]),
    "lqr": ("controller.lqr.angle_deg", [2.0, 5.0, 10.0, 20.0, 40.0]),
}
TUNING_SCENARIOS = ["step_flight", "figure8_flight", "small_quad_flight"]
CASES = [  # name, scenario, extra --set, what it shows
    ("step (ideal)", "step", [], "Sec. 5.2: ideal force, true state, calm air"),
    ("figure-8 (ideal)", "figure8", [], "Sec. 7.2 route: ideal force, true state"),
    ("step as flown", "step_flight", [], "attitude loop, sensors, 3.5 m/s wind with gusts"),
    ("figure-8 as flown", "figure8_flight", [], "attitude loop, sensors, wind with gusts"),
    ("step, cable 3.4 m (tuned 4.2)", "step_flight",
     ["load.length=3.4", "controller.model.load_length=4.2"],
     "every controller and the damping believe L = 4.2 m"),
    ("step, cable 5.0 m (tuned 4.2)", "step_flight",
     ["load.length=5.0", "controller.model.load_length=4.2"],
     "every controller and the damping believe L = 4.2 m"),
    ("step, payload 0.5 kg", "step_flight", ["load.mass=0.5"], "twice the payload, known"),
    ("second vehicle", "small_quad_flight", [], "1.2 kg quadrotor, 0.3 kg on 1.5 m, as flown"),
]
COLUMNS = [("nominal_error_mean_m", "UAV err mean [m]", "%.3f"),
           ("nominal_error_max_m", "UAV err max [m]", "%.2f"),
           ("load_error_mean_m", "load err mean [m]", "%.3f"),
           ("load_error_max_m", "load err max [m]", "%.2f"),
           ("time_to_goal_s", "t to 0.5 m [s]", "%.1f"),
           ("swing_peak_deg", "peak swing [deg]", "%.1f"),
           ("swing_residual_rms_deg", "residual [deg]", "%.2f"),
           ("oscillation_rms_deg", "osc. about mean [deg]", "%.2f"),
           ("tilt_rms_deg", "tilt RMS [deg]", "%.1f"),
           ("thrust_dev_rms_pct", "thrust dev RMS [%]", "%.1f"),
           ("saturation_time_s", "saturated [s]", "%.1f")]


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 5):  # 5: a run did not complete (it is a row, not an error)
        sys.exit(f"benchmark: {' '.join(cmd)} failed ({p.returncode}):\n{p.stderr}")
    return p


def compare(slung, scenario, sets, controllers, modes, out, log=False):
    cmd = [slung, "compare", f"scenarios/{scenario}.yaml", "--controllers", ",".join(controllers),
           "--modes", modes, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    if not log:
        cmd.append("--no-log")
    run(cmd)
    with open(os.path.join(out, "compare.json")) as fh:
        return json.load(fh)["runs"]


def cell(v, fmt):
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt % v


def tune(slung, out):
    chosen, lines = {}, []
    lines.append("| controller | parameter | value | J (" + " + ".join(TUNING_SCENARIOS) + ") |")
    lines.append("|---|---|---|---|")
    for ctrl, (path, grid) in TUNING.items():
        best = None
        for v in grid:
            cost, failed = 0.0, ""
            for sc in TUNING_SCENARIOS:
                row = compare(slung, sc, [f"{path}={v}"], [ctrl], "none",
                              os.path.join(out, "tuning", ctrl, f"{v}", sc))[0]
                if row["status"] != "completed" or row["oscillation_rms_deg"] is None:
                    cost, failed = math.inf, f" ({row['status']} on {sc})"
                    break
                cost += row["nominal_error_mean_m"] / 0.1 + row["oscillation_rms_deg"] / 1.0
            lines.append(f"| {ctrl} | `{path}` | {v:g} | {cell(cost, '%.2f')}{failed} |")
            if best is None or cost < best[1]:
                best = (v, cost)
        chosen[ctrl] = f"{path}={best[0]:g}"
    return chosen, lines


def case_table(rows):
    head = "| controller / mode | status | " + " | ".join(c[1] for c in COLUMNS) + " |"
    out = [head, "|" + "---|" * (len(COLUMNS) + 2)]
    for r in rows:
        ok = r["status"] == "completed"
        cells = [cell(r.get(k) if ok else None, f) for k, _, f in COLUMNS]
        out.append(f"| {r['label']} | {r['status']} | " + " | ".join(cells) + " |")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--slung", default="build/slung")
    ap.add_argument("--out", default="results/benchmark")
    ap.add_argument("--update-doc", default=None)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--tuned", default=None,
                    help="fly these values (PATH=VALUE,...) instead of the tuning's choice "
                         "(the tuning table is still measured)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    chosen, tuning_lines = tune(a.slung, a.out)
    tuned_sets = list(chosen.values()) if a.tuned is None else a.tuned.split(",")
    md = ["### Tuning (the same procedure for every baseline)", "", *tuning_lines, "",
          "Chosen: " + ", ".join(f"`{s}`" for s in tuned_sets) + ".", ""]

    for i, (name, sc, sets, what) in enumerate(CASES):
        out = os.path.join(a.out, f"case{i}_{sc}")
        rows = compare(a.slung, sc, sets + tuned_sets, CONTROLLERS, MODES, out,
                       log=(sc == "step_flight" and not sets))
        cmd = f"slung compare scenarios/{sc}.yaml --controllers {','.join(CONTROLLERS)} --modes {MODES}"
        cmd += "".join(f" --set {s}" for s in sets + tuned_sets)
        md += [f"### {name}", "", f"{what}. `{cmd}`", "", *case_table(rows), ""]
        if sc == "step_flight" and not sets:
            plot_src = out

    # the reference: the paper's controller in every damping mode, on the as-flown cases
    all_modes = "none,zv,zvd,ei,df,zv+df,zv+df+sigmoid"
    for sc, title in (("step_flight", "step as flown"), ("figure8_flight", "figure-8 as flown")):
        rows = compare(a.slung, sc, [], ["backstepping"], all_modes,
                       os.path.join(a.out, "reference_" + sc))
        cmd = f"slung compare scenarios/{sc}.yaml --controllers backstepping --modes {all_modes}"
        md += [f"### The reference in every damping mode: {title}", "", f"`{cmd}`", "",
               *case_table(rows), ""]

    # gusts: 20 seeds per controller and mode, on both as-flown scenarios
    grid_seeds = "[" + ",".join(str(s) for s in range(1, a.seeds + 1)) + "]"
    keys = [("nominal_error_mean_m", "UAV err mean [m]", "%.3f"),
            ("load_error_mean_m", "load err mean [m]", "%.3f"),
            ("swing_peak_deg", "peak swing [deg]", "%.1f"),
            ("oscillation_rms_deg", "osc. about mean [deg]", "%.2f"),
            ("tilt_rms_deg", "tilt RMS [deg]", "%.1f")]
    for sc, title in (("step_flight", "step as flown"), ("figure8_flight", "figure-8 as flown")):
        sweep_out = os.path.join(a.out, "gusts_" + sc)
        shutil.rmtree(sweep_out, ignore_errors=True)  # a fresh campaign every time
        cmd = [a.slung, "sweep", f"scenarios/{sc}.yaml", "--grid",
               f"controller.type=[{','.join(CONTROLLERS)}]", "--grid", f"damping.mode=[{MODES}]",
               "--grid", f"wind.turbulence.seed={grid_seeds}", "--threads", "2", "--out", sweep_out]
        for s in tuned_sets:
            cmd += ["--set", s]
        run(cmd)
        with open(os.path.join(sweep_out, "aggregate.json")) as fh:
            agg = json.load(fh)
        md += [f"### Gusts: {title} over {a.seeds} gust seeds (median / worst)", "",
               "`" + " ".join(["slung"] + cmd[1:]) + "`", "",
               "| controller / mode | runs completed | " + " | ".join(k[1] for k in keys) + " |",
               "|" + "---|" * (len(keys) + 2)]
        for c in CONTROLLERS:
            for m in MODES.split(","):
                g = agg["groups"].get(f"controller={c},mode={m}")
                if g is None:
                    continue
                done = g.get("status", {}).get("completed", 0)
                cells = []
                for k, _, f in keys:
                    st = g["metrics"].get(k, {})
                    cells.append(f"{cell(st.get('p50'), f)} / {cell(st.get('max'), f)}")
                md.append(f"| {c}/{m} | {done} of {g['count']} | " + " | ".join(cells) + " |")
        md.append("")

    # ArduPilot's law against the payload GNSS it reads
    md += ["### ardupilot_slung against its payload GNSS (velocity noise, 10 Hz, 0.1 s latency)", "",
           "| scenario | `SLUP_VEL_P` | velocity noise [m/s] | status | peak swing [deg] | osc. about mean [deg] | UAV err mean [m] |",
           "|---|---|---|---|---|---|---|"]
    for sc in ("step_flight", "figure8_flight", "small_quad_flight"):
        for vp in (0.1, 0.5):
            for noise in (0.0, 0.02, 0.05):
                row = compare(a.slung, sc, [f"controller.ardupilot_slung.vel_p={vp}",
                                            f"sensors.payload.velocity_noise={noise}"],
                              ["ardupilot_slung"], "none",
                              os.path.join(a.out, "payload_noise", sc, f"{vp}_{noise}"))[0]
                ok = row["status"] == "completed"
                md.append(f"| {sc} | {vp:g} | {noise:g} | {row['status']} | "
                          f"{cell(row['swing_peak_deg'] if ok else None, '%.1f')} | "
                          f"{cell(row['oscillation_rms_deg'] if ok else None, '%.2f')} | "
                          f"{cell(row['nominal_error_mean_m'] if ok else None, '%.3f')} |")
    md += ["", "`slung compare scenarios/SCENARIO.yaml --controllers ardupilot_slung --modes none "
           "--set controller.ardupilot_slung.vel_p=VP --set sensors.payload.velocity_noise=NOISE`", ""]

    # the figure
    run([a.slung, "plot", plot_src, "--out", os.path.join(a.out, "figures")])
    fig = os.path.join(a.out, "figures", "figures", "compare_benchmark.png")

    text = "\n".join(md)
    with open(os.path.join(a.out, "tables.md"), "w") as fh:
        fh.write(text)
    if a.update_doc:
        with open(a.update_doc) as fh:
            doc = fh.read()
        start, end = "<!-- benchmark tables: tools/benchmark.py -->", "<!-- end of benchmark tables -->"
        i, j = doc.index(start) + len(start), doc.index(end)
        with open(a.update_doc, "w") as fh:
            fh.write(doc[:i] + "\n" + text + "\n" + doc[j:])
        if os.path.isfile(fig):
            shutil.copy(fig, os.path.join(os.path.dirname(a.update_doc), "figures",
                                          "benchmark_step_flight.png"))
    print(f"wrote {a.out}/tables.md" + (f" and {a.update_doc}" if a.update_doc else ""))


if __name__ == "__main__":
    main()
