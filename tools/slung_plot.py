#!/usr/bin/python3
"""Draw the paper's figures from slung outputs and write a self-contained index.html.

Called by `slung plot DIR` as
    slung_plot.py --out OUT [--pdf] --version V  RUN_OR_COMPARE_DIR=FIGURE_DIR ...
where each FIGURE_DIR already holds figdata.json (written by slung from the library).
Uses only Debian's python3-matplotlib and python3-numpy. Exit status 2 on unusable input.
"""
import argparse
import base64
import csv
import html
import json
import math
import os
import sys
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import psd  # noqa: E402
import replay  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

WIDE = (8.0, 4.5)   # inches at 100 dpi: 800 x 450 px
TALL = (8.0, 7.0)   # 800 x 700 px
DPI = 100
DEG = 180.0 / math.pi


class InputError(Exception):
    pass


def load_log(run_dir):
    path = os.path.join(run_dir, "log.csv")
    if not os.path.isfile(path):
        raise InputError(f"{run_dir}: no log.csv")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty file warns before it fails
            data = np.genfromtxt(path, delimiter=",", names=True)
    except Exception as e:  # numpy raises several kinds
        raise InputError(f"{path}: not a slung log ({one_line(e)})")
    if data.ndim == 0 or len(data) < 2 or "t_s" not in data.dtype.names:
        raise InputError(f"{path}: not a slung log (no t_s column or fewer than 2 rows)")
    return data


def load_json(path):
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: {e}")


def vec(log, prefix, suffix):
    return np.column_stack([log[f"{prefix}_{a}_{suffix}"] for a in "ned"])


def write_atomically(path, write):
    """write(tmp) into a temporary beside path, synced, then renamed: complete or absent."""
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        write(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise OSError(e.errno, e.strerror or str(e), path) from e
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def save(fig, out_dir, name, pdf, written):
    fig.tight_layout()
    path = os.path.join(out_dir, name + ".png")
    write_atomically(path, lambda tmp: fig.savefig(tmp, dpi=DPI, format="png"))
    if pdf:
        write_atomically(os.path.join(out_dir, name + ".pdf"), lambda tmp: fig.savefig(tmp, format="pdf"))
    plt.close(fig)
    written.append(path)


def finish(ax, xlabel, ylabel, title=None, legend=8):
    """Label, grid and legend of one axes."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(fontsize=legend)


def mode_label(summary):
    return summary.get("damping_mode", "none")


# ---- figures of one or several runs (overlaid) ----------------------------------------

def fig_tracking_error(runs, out, pdf, written, name):
    fig, ax = plt.subplots(figsize=WIDE)
    for label, log, _ in runs:
        err = np.linalg.norm(vec(log, "p", "m") - vec(log, "r", "m"), axis=1)
        ax.plot(log["t_s"], err, label=label)
    finish(ax, "time [s]", "tracking error |p - r| [m]", "Tracking error (paper Figs. 6, 20)")
    save(fig, out, name, pdf, written)


def fig_wind(runs, out, pdf, written, name):
    fig, ax = plt.subplots(figsize=WIDE)
    for label, log, summary in runs:
        ax.plot(log["t_s"], np.linalg.norm(vec(log, "w_hat", "N"), axis=1), label=f"|w_hat| {label}")
    w = np.linalg.norm(runs[0][2].get("wind_mean_N", [0, 0, 0]))
    ax.axhline(w, color="k", ls="--", lw=1, label=f"true |w| = {w:.3g} N")
    finish(ax, "time [s]", "wind force estimate [N]", "Wind-estimate magnitude (paper Figs. 7, 21)")
    save(fig, out, name, pdf, written)


def fig_load_angles(runs, figdata, out, pdf, written, name):
    fig = plt.figure(figsize=TALL)
    ax_phi = fig.add_subplot(3, 1, 1)
    ax_th = fig.add_subplot(3, 1, 2, sharex=ax_phi)
    ax_psd = fig.add_subplot(3, 2, 5)
    ax_sw = fig.add_subplot(3, 2, 6)
    fn = figdata["omega_n_true"] / (2 * math.pi)
    for label, log, _ in runs:
        t = log["t_s"]
        ax_phi.plot(t, log["phi_L_rad"] * DEG, label=label)
        ax_th.plot(t, log["theta_L_rad"] * DEG, label=label)
        fs = 1.0 / (t[1] - t[0])
        f, P = psd.welch(log["theta_L_rad"] * DEG, fs)
        f2, P2 = psd.welch(log["phi_L_rad"] * DEG, fs)
        ax_psd.semilogy(f, P + P2 + 1e-12, label=label)
        ax_sw.plot(t, log["swing_deg"], label=label)
    ax_phi.set_ylabel("phi_L [deg]")
    ax_th.set_ylabel("theta_L [deg]")
    ax_th.set_xlabel("time [s]")
    ax_phi.set_title("Load angles (paper Figs. 8, 17, 22)")
    ax_phi.legend(fontsize=8)
    ax_psd.axvline(fn, color="k", ls="--", lw=1, label=f"sqrt(g/L)/2pi = {fn:.3f} Hz")
    ax_psd.set_xlim(0, 4 * fn)
    ax_psd.set_xlabel("frequency [Hz]")
    ax_psd.set_ylabel("PSD phi+theta [deg^2/Hz]")
    ax_psd.legend(fontsize=7)
    ax_sw.set_xlabel("time [s]")
    ax_sw.set_ylabel("swing from vertical [deg]")
    for a in (ax_phi, ax_th, ax_psd, ax_sw):
        a.grid(True, alpha=0.3)
    save(fig, out, name, pdf, written)


def estimated(log):
    """whether a run flew on the swing estimator (estimator.type imu or imu+encoders)"""
    names = log.dtype.names
    return "est_sigma_phi_L_rad" in names and "est_phi_L_rad" in names and \
        float(np.max(np.abs(log["est_sigma_phi_L_rad"]))) > 0.0


def fig_estimate(runs, figdata, out, pdf, written, name):
    """the swing estimator against the truth (issue 13): the angles with their 2-sigma band,
    the error, and the cable length it holds (identified or not) against the true one"""
    runs = [r for r in runs if estimated(r[1])]
    if not runs:
        return
    fig = plt.figure(figsize=TALL)
    ax_phi = fig.add_subplot(4, 1, 1)
    ax_th = fig.add_subplot(4, 1, 2, sharex=ax_phi)
    ax_err = fig.add_subplot(4, 1, 3, sharex=ax_phi)
    ax_len = fig.add_subplot(4, 1, 4, sharex=ax_phi)
    true_length = 9.81 / figdata["omega_n_true"] ** 2 if figdata.get("omega_n_true") else None
    for i, (label, log, _) in enumerate(runs):
        t = log["t_s"]
        c = f"C{i}"
        for ax, angle, sigma in ((ax_phi, "phi_L", "est_sigma_phi_L_rad"), (ax_th, "theta_L", "est_sigma_theta_L_rad")):
            est = log["est_" + angle + "_rad"] * DEG
            two = 2.0 * log[sigma] * DEG
            ax.plot(t, log[angle + "_rad"] * DEG, color=c, lw=1.0, label=f"{label}: truth")
            ax.plot(t, est, color=c, lw=1.0, ls="--", label=f"{label}: estimate")
            ax.fill_between(t, est - two, est + two, color=c, alpha=0.15, lw=0)
        err = np.hypot(log["est_phi_L_rad"] - log["phi_L_rad"], log["est_theta_L_rad"] - log["theta_L_rad"]) * DEG
        ax_err.plot(t, err, color=c, lw=1.0, label=label)
        ax_len.plot(t, log["est_L_m"], color=c, lw=1.0, label=f"{label}: estimator")
        ax_len.fill_between(t, log["est_L_m"] - 2 * log["est_sigma_L_m"], log["est_L_m"] + 2 * log["est_sigma_L_m"],
                            color=c, alpha=0.15, lw=0)
        if "damping_L_m" in log.dtype.names:
            ax_len.plot(t, log["damping_L_m"], color=c, lw=1.0, ls=":", label=f"{label}: damping tuned for")
    if true_length:
        ax_len.axhline(true_length, color="k", lw=1.0, ls="--", label=f"true cable {true_length:.2f} m")
    ax_phi.set_ylabel("phi_L [deg]")
    ax_th.set_ylabel("theta_L [deg]")
    ax_err.set_ylabel("|error| [deg]")
    ax_len.set_ylabel("cable L [m]")
    ax_len.set_xlabel("time [s]")
    ax_phi.set_title("Swing estimator against the truth (band: 2 sigma)")
    for a in (ax_phi, ax_th, ax_err, ax_len):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=6)
    save(fig, out, name, pdf, written)


def fig_distance(runs, out, pdf, written, name):
    fig, ax = plt.subplots(figsize=WIDE)
    for i, (label, log, _) in enumerate(runs):
        p = vec(log, "p", "m")
        r = vec(log, "r", "m")
        p0 = p[0]
        line, = ax.plot(log["t_s"], np.linalg.norm(p - p0, axis=1), label=f"UAV {label}")
        ax.plot(log["t_s"], np.linalg.norm(r - p0, axis=1), ls="--", color=line.get_color(), lw=1,
                label=f"reference {label}")
        if i == 0:
            rn = np.column_stack([log[f"r_nom_{a}_m"] for a in "ned"])
            ax.plot(log["t_s"], np.linalg.norm(rn - p0, axis=1), color="k", lw=0.8, ls=":",
                    label="nominal reference (before shaping)")
    finish(ax, "time [s]", "distance from start [m]", "Distance travelled (paper Figs. 5, 18)")
    save(fig, out, name, pdf, written)


def fig_path(runs, out, pdf, written, name):
    fig, ax = plt.subplots(figsize=WIDE)
    for label, log, _ in runs:
        ax.plot(log["p_e_m"], log["p_n_m"], label=f"UAV {label}")
    log0 = runs[0][1]
    ax.plot(log0["r_nom_e_m"], log0["r_nom_n_m"], "k:", lw=0.8, label="nominal reference")
    ax.set_aspect("equal", adjustable="datalim")
    finish(ax, "east [m]", "north [m]", "North-east path (paper Fig. 19)")
    save(fig, out, name, pdf, written)


def fig_reference_speed(runs, figdata, out, pdf, written, name):
    fig, ax = plt.subplots(figsize=WIDE)
    for label, log, _ in runs:
        ax.plot(log["t_s"], np.linalg.norm(vec(log, "dr", "mps"), axis=1), label=label)
    vmax = figdata["limits"]["v_max"]
    ax.axhline(vmax, color="k", ls="--", lw=1, label=f"v_max = {vmax:g} m/s")
    finish(ax, "time [s]", "reference speed |dr| [m/s]",
           "Reference speed given to the controller (delayed-feedback peaks, paper Fig. 12)")
    save(fig, out, name, pdf, written)


def fig_schedule(runs, out, pdf, written, name):
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=WIDE, sharex=True)
    for label, log, _ in runs:
        ax1.plot(log["t_s"], log["schedule_S"], label=label)
        ax2.plot(log["t_s"], log["swing_deg"], label=label)
    ax1.set_ylabel("weight of xi_D, S(p_k)")
    ax1.set_ylim(-0.05, 1.05)
    ax1.set_title("Sigmoid-scheduled delayed feedback (paper Fig. 15)")
    ax2.set_ylabel("swing [deg]")
    ax2.set_xlabel("time [s]")
    for a in (ax1, ax2):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    save(fig, out, name, pdf, written)


# ---- figures from figdata.json (the library's reference model, shapers, sigmoid) -------

def fig_reference_model(fd, out, pdf, written):
    f4 = fd["fig4"]
    lim = fd["limits"]
    fig, axes = plt.subplots(4, 1, figsize=TALL, sharex=True)
    rows = [("r", "position [m]", None), ("dr", "velocity [m/s]", lim["v_max"]),
            ("ddr", "acceleration [m/s^2]", lim["a_max"]), ("dddr", "jerk [m/s^3]", lim["j_max"])]
    for ax, (key, ylabel, limit) in zip(axes, rows):
        ax.plot(f4["t"], f4[key + "_lin"], "--", label="linear filter (53)")
        ax.plot(f4["t"], f4[key + "_sat"], label="saturated cascade (54)-(58)")
        if limit is not None:
            ax.axhline(limit, color="k", lw=0.8, ls=":")
            ax.axhline(-limit, color="k", lw=0.8, ls=":", label="limit")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"Reference-model step of {fd['step_distance_m']:.3g} m (paper Fig. 4)")
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time [s]")
    save(fig, out, "fig04_reference_model", pdf, written)


def fig_shapers(fd, out, pdf, written):
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=WIDE)
    for i, (name, e) in enumerate(fd["shapers"].items()):
        t = np.asarray(e["t"]) + 0.03 * i
        ax1.stem(t, e["A"], linefmt=f"C{i}-", markerfmt=f"C{i}o", basefmt=" ", label=name.upper())
        ax2.plot(e["ratio"], np.asarray(e["V"]) * 100, f"C{i}", label=name.upper())
    ax1.set_xlabel("time [s]")
    ax1.set_ylabel("impulse amplitude A_i")
    ax1.set_title("Shaper impulses (paper Fig. 9)")
    ax1.legend(fontsize=8)
    ax2.axhline(5, color="k", lw=0.8, ls=":", label="5 %")
    ax2.set_xlabel("frequency / design frequency")
    ax2.set_ylabel("residual vibration [%]")
    ax2.set_title("Sensitivity")
    ax2.legend(fontsize=8)
    for a in (ax1, ax2):
        a.grid(True, alpha=0.3)
    save(fig, out, "fig09_shaper_impulses", pdf, written)


def fig_shaped_step(fd, out, pdf, written):
    f10 = fd["fig10"]
    fig, ax = plt.subplots(figsize=WIDE)
    ax.plot(f10["t"], f10["nominal"], "k", label="nominal reference")
    for name in ("zv", "zvd", "ei"):
        ax.plot(f10["t"], f10[name], label=f"{name.upper()}-shaped")
    finish(ax, "time [s]", "reference position along the step [m]", "Input shaping of the reference (paper Fig. 10)")
    save(fig, out, "fig10_shaped_step", pdf, written)


def fig_sigmoid(fd, out, pdf, written):
    s = fd["sigmoid"]
    fig, ax = plt.subplots(figsize=WIDE)
    ax.plot(s["p"], s["S"])
    ax.axvline(s["p_c"], color="k", lw=0.8, ls=":", label=f"p_c = {s['p_c']:g}")
    finish(ax, "p_k: fraction of recent reference accelerations below a_t", "S(p_k)",
           f"Sigmoid gain schedule, k = {s['k']:g} (paper Fig. 13)")
    save(fig, out, "fig13_sigmoid", pdf, written)


# ---- a sweep (slung sweep) ------------------------------------------------------------

def grid_axes(src):
    """The two --grid parameters of a sweep and their values in grid order, or None."""
    path = os.path.join(src, "sweep.json")
    if not os.path.isfile(path):
        return None
    grids = load_json(path).get("grid") or []
    if len(grids) != 2:
        return None
    import yaml  # Debian's python3-yaml
    axes = []
    for g in grids:
        name, _, values = g.partition("=")
        try:
            vals = yaml.safe_load(values)
        except yaml.YAMLError as e:
            raise InputError(f"{path}: grid {g!r} is not a YAML list ({e})")
        if not isinstance(vals, list) or not vals:
            raise InputError(f"{path}: grid {g!r} is not a list")
        axes.append((name, [str(v) for v in vals]))
    return axes


def fig_grid_heat_maps(src, rows, out, pdf, written):
    """Two-parameter grids: the median over a cell's completed runs of the ranked metric
    (best.json), the residual swing, the oscillation about the mean and the tracking error,
    as heat maps with the values written in the cells; the best cell starred, cells with
    runs that did not complete marked."""
    axes = grid_axes(src)
    if axes is None:
        return
    (xname, xvals), (yname, yvals) = axes
    best_path = os.path.join(src, "best.json")
    best = load_json(best_path) if os.path.isfile(best_path) else None
    metrics = ["swing_residual_rms_deg", "oscillation_rms_deg", "tracking_error_mean_m"]
    if best and best.get("metric") in rows[0] and best["metric"] not in metrics:
        metrics.insert(0, best["metric"])
    # runs.csv quotes the grid values as given; match them as text after YAML's reading
    import yaml
    def key(v):
        try:
            return str(yaml.safe_load(v))
        except yaml.YAMLError:
            return v
    xk, yk = [key(v) for v in xvals], [key(v) for v in yvals]
    for metric in metrics:
        if metric not in rows[0]:
            continue
        grid = np.full((len(yk), len(xk)), np.nan)
        failed = np.zeros((len(yk), len(xk)), dtype=int)
        for j, yv in enumerate(yk):
            for i, xv in enumerate(xk):
                cell = [r for r in rows if key(r[xname]) == xv and key(r[yname]) == yv]
                vals = [float(r[metric]) for r in cell if r["status"] == "completed" and r[metric] != ""]
                failed[j, i] = sum(1 for r in cell if r["status"] != "completed")
                if vals:
                    grid[j, i] = float(np.median(vals))
        fig, ax = plt.subplots(figsize=WIDE)
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, label=metric)
        ax.set_xticks(range(len(xvals)), xvals)
        ax.set_yticks(range(len(yvals)), yvals)
        finite = grid[np.isfinite(grid)]
        mid = (finite.min() + finite.max()) / 2 if finite.size else 0.0
        for j in range(len(yk)):
            for i in range(len(xk)):
                text = "-" if not np.isfinite(grid[j, i]) else f"{grid[j, i]:.3g}"
                if failed[j, i]:
                    text += f"\n{failed[j, i]} failed"
                ax.text(i, j, text, ha="center", va="center", fontsize=8,
                        color="white" if np.isfinite(grid[j, i]) and grid[j, i] < mid else "black")
        if finite.size:
            maximize = bool(best and best.get("metric") == metric and best.get("maximize"))
            flat = np.where(np.isfinite(grid), grid, -np.inf if maximize else np.inf)
            j, i = np.unravel_index(np.argmax(flat) if maximize else np.argmin(flat), grid.shape)
            ax.plot(i + 0.35, j + 0.3, marker="*", ms=14, mfc="red", mec="white", mew=0.8)
        ax.set_xlabel(xname)
        ax.set_ylabel(yname)
        ax.set_title(f"{metric}: median over each cell's runs ({'greatest' if best and best.get('metric') == metric and best.get('maximize') else 'least'} starred)",
                     fontsize=10)
        fig.tight_layout()
        save(fig, out, f"sweep_heat_map_{metric}", pdf, written)


def plot_sweep(src, out, pdf):
    agg = load_json(os.path.join(src, "aggregate.json"))
    path = os.path.join(src, "runs.csv")
    import csv
    try:
        with open(path, newline="") as fh:
            table_rows = list(csv.DictReader(fh))
    except (OSError, csv.Error) as e:
        raise InputError(f"{path}: not a slung runs.csv ({e})")
    if not table_rows or "status" not in table_rows[0]:
        raise InputError(f"{path}: not a slung runs.csv")

    def col(name, numeric=True):
        vals = [r[name] for r in table_rows]
        if not numeric:
            return np.array(vals)
        return np.array([float(v) if v != "" else np.nan for v in vals])

    # the groups: damping modes, or controller/mode where the campaign varies the controller
    group = col("damping_mode", False)
    if "controller" in table_rows[0] and len(set(r["controller"] for r in table_rows)) > 1:
        group = np.array([f'{r["controller"]}/{r["damping_mode"]}' for r in table_rows])
    runs = {"status": col("status", False), "damping_mode": group,
            "load_length_m": col("load_length_m"), "tuning_length_m": col("tuning_length_m"),
            "swing_residual_rms_deg": col("swing_residual_rms_deg"),
            "tracking_error_mean_m": col("tracking_error_mean_m")}
    written = []
    ok = runs["status"] == "completed"
    modes = sorted(set(str(m) for m in runs["damping_mode"]))
    # residual swing against the cable-length error: the shapers' measured sensitivity
    fig, ax = plt.subplots(figsize=WIDE)
    err = (runs["load_length_m"] - runs["tuning_length_m"]) / runs["tuning_length_m"] * 100
    for m in modes:
        sel = ok & (runs["damping_mode"] == m)
        if np.any(sel):
            order = np.argsort(err[sel])
            ax.plot(err[sel][order], runs["swing_residual_rms_deg"][sel][order], "o", ms=3, label=m)
    finish(ax, "cable-length error (true - tuned) / tuned [%]", "residual swing RMS [deg]",
           "Residual swing against cable-length error, per damping mode (and controller)")
    save(fig, out, "sweep_residual_vs_length_error", pdf, written)
    # tracking-error histograms
    fig, ax = plt.subplots(figsize=WIDE)
    for m in modes:
        sel = ok & (runs["damping_mode"] == m)
        if np.any(sel):
            ax.hist(runs["tracking_error_mean_m"][sel], bins=20, histtype="step", label=m)
    finish(ax, "mean tracking error |p - r| [m]", "runs", "Tracking error over the campaign")
    save(fig, out, "sweep_tracking_error_hist", pdf, written)
    fig_grid_heat_maps(src, table_rows, out, pdf, written)
    n_bad = int(np.sum(~ok))
    info = {"scenario": agg.get("scenario"), "runs": agg.get("runs"), "seed": agg.get("seed"),
            "not_ok": n_bad, "slung_version": agg.get("slung_version")}
    return {"kind": "sweep", "info": info, "figures": written, "src": src, "aggregate": agg}


def plot_analysis(src, out, pdf):
    """The loop analysis of `slung analyze`: eigenvalues in the z-plane, and the stability
    maps when it was run with --map (and the simulated boundary of --check)."""
    a = load_json(os.path.join(src, "analysis.json"))
    written = []
    if not a.get("valid"):
        return {"kind": "analysis", "info": {"scenario": a.get("scenario"), "why": a.get("why")},
                "figures": written, "src": src}
    # eigenvalues and the unit circle; the swing modes marked
    fig, ax = plt.subplots(figsize=(6, 6))
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), "k-", lw=0.8, label="|z| = 1")
    z = np.array(a.get("eigenvalues", []), dtype=float).reshape(-1, 2)
    if len(z):
        ax.plot(z[:, 0], z[:, 1], "x", ms=4, color="C0", label="eigenvalues of A")
    sw = np.array([m["z"] for m in a.get("swing_modes", [])], dtype=float).reshape(-1, 2)
    if len(sw):
        ax.plot(sw[:, 0], sw[:, 1], "o", mfc="none", ms=9, color="C3", label="swing modes")
        ax.plot(sw[:, 0], -sw[:, 1], "o", mfc="none", ms=9, color="C3")
    ax.set_aspect("equal")
    finish(ax, "Re z", "Im z", f'Closed-loop eigenvalues ({a.get("damping_mode")}, radius '
           f'{a.get("spectral_radius", float("nan")):.5f})')
    save(fig, out, "analysis_eigenvalues", pdf, written)
    # zoom on the swing modes near z = 1
    if len(sw):
        fig, ax = plt.subplots(figsize=WIDE)
        t = np.linspace(-0.3, 0.3, 200)
        ax.plot(np.cos(t), np.sin(t), "k-", lw=0.8, label="|z| = 1")
        near = z[np.hypot(z[:, 0] - 1, z[:, 1]) < 0.2] if len(z) else z
        ax.plot(near[:, 0], near[:, 1], "x", ms=5, color="C0", label="eigenvalues of A")
        ax.plot(sw[:, 0], sw[:, 1], "o", mfc="none", ms=10, color="C3", label="swing modes")
        finish(ax, "Re z", "Im z", "Eigenvalues near z = 1 (the slow modes)")
        save(fig, out, "analysis_eigenvalues_near_1", pdf, written)
    m = a.get("stability_map")
    if m:
        gains = np.array(m["gains"], dtype=float)
        delays = np.array(m["delays_s"], dtype=float)
        rad = np.array([[np.nan if v is None else v for v in row] for row in m["spectral_radius"]],
                       dtype=float)
        fig, ax = plt.subplots(figsize=WIDE)
        pc = ax.pcolormesh(delays, gains, rad, shading="nearest", cmap="RdYlGn_r",
                           vmin=min(0.99, np.nanmin(rad)), vmax=max(1.01, np.nanmax(rad)))
        fig.colorbar(pc, ax=ax, label="spectral radius of A")
        if np.nanmin(rad) < 1 < np.nanmax(rad):
            ax.contour(delays, gains, rad, levels=[1.0], colors="k", linewidths=1.5)
        fb = a.get("feedback", {})
        ax.plot([fb.get("delay_s")], [fb.get("gain")], "k*", ms=12, label="configured (G_d, tau_d)")
        chk = a.get("check", [])
        pts = [(c["delay_s"], c["simulated_critical_gain"]) for c in chk
               if isinstance(c.get("simulated_critical_gain"), (int, float))]
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "ws", mec="k", ms=7,
                    label="boundary found by simulation")
        finish(ax, "feedback delay tau_d [s]", "feedback gain G_d [-]",
               "Stability map (black line: |z| = 1, predicted boundary)")
        save(fig, out, "analysis_stability_map", pdf, written)
    cm = a.get("cable_map")
    if cm:
        L = np.array([r["length_m"] for r in cm], dtype=float)
        zeta = np.array([np.nan if r["swing_damping_ratio"] is None else r["swing_damping_ratio"]
                         for r in cm], dtype=float)
        radius = np.array([np.nan if r["spectral_radius"] is None else r["spectral_radius"]
                           for r in cm], dtype=float)
        fig, (a1, a2) = plt.subplots(2, 1, figsize=WIDE, sharex=True)
        a1.plot(L, zeta, "o-")
        a1.axhline(0, color="k", lw=0.8)
        finish(a1, None, "swing damping ratio [-]", "Over the true cable length (tuning kept)", legend=0)
        a2.plot(L, radius, "o-", color="C1")
        a2.axhline(1, color="k", lw=0.8)
        finish(a2, "true cable length [m]", "spectral radius", legend=0)
        save(fig, out, "analysis_cable_map", pdf, written)
    info = {"scenario": a.get("scenario"), "damping_mode": a.get("damping_mode"),
            "stable": a.get("stable"), "spectral_radius": a.get("spectral_radius"),
            "gain_margin": a.get("margins", {}).get("gain_margin"),
            "delay_margin_s": a.get("margins", {}).get("delay_margin_s")}
    return {"kind": "analysis", "info": info, "figures": written, "src": src}


BENCHMARK_BARS = [("nominal_error_mean_m", "UAV tracking error, mean [m]"),
                  ("load_error_mean_m", "load tracking error, mean [m]"),
                  ("swing_peak_deg", "peak swing [deg]"),
                  ("oscillation_rms_deg", "oscillation about the mean [deg]"),
                  ("tilt_rms_deg", "tilt RMS [deg]"),
                  ("time_to_goal_s", "time to within 0.5 m [s]")]


def fig_benchmark(rows, out, pdf, written, name):
    """The controller comparison: one bar per run for each benchmark metric."""
    labels = [r["label"] for r in rows]
    # one colour per controller, so that its modes stand side by side in it
    order = list(dict.fromkeys(str(r.get("controller")) for r in rows))
    colors = [f"C{order.index(str(r.get('controller'))) % 10}" for r in rows]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, (key, title) in zip(axes.flat, BENCHMARK_BARS):
        vals = [r.get(key) if r.get("status") == "completed" else None for r in rows]
        ys = [v if isinstance(v, (int, float)) else 0.0 for v in vals]
        bars = ax.bar(range(len(labels)), ys, color=colors)
        for b, v in zip(bars, vals):
            if v is None:
                ax.text(b.get_x() + b.get_width() / 2, 0, "n/a", ha="center", va="bottom", fontsize=7)
        pos = [y for y in ys if y > 0]
        if pos and max(pos) > 30 * min(pos):  # one outlier would flatten the rest
            ax.set_yscale("log")
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=35, ha="right", fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    save(fig, out, name, pdf, written)


# ---- per target ----------------------------------------------------------------------

def one_line(e):
    """An exception's message on one line (numpy's and matplotlib's span several)."""
    return " ".join(str(e).split())[:300]


def draw(src, fig, *args):
    """One figure: data it cannot draw (a run too short for a spectrum, values beyond what an
    axis can show) skip that figure with a one-line warning, never the report; a write
    error (OSError) still fails the command."""
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fig(*args)
    except OSError:
        raise
    except Exception as e:  # noqa: BLE001 - any drawing failure is reported, not raised
        name = args[-1] if isinstance(args[-1], str) else fig.__name__
        print(f"slung plot: warning: {src}: {name} not drawn ({one_line(e)})", file=sys.stderr)
    finally:
        plt.close("all")


def plot_estimate(src, out, pdf):
    """`slung estimate`: the load angles forward and smoothed against the log's truth, and
    their error."""
    summary = load_json(os.path.join(src, "estimate.json"))
    path = os.path.join(src, "estimate.csv")
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    if len(rows) < 2:
        raise InputError(f"{path}: no rows")
    head = rows[0]
    col = {}
    for i, name in enumerate(head):
        col[name] = np.array([float(r[i]) if i < len(r) and r[i] != "" else np.nan for r in rows[1:]])
    written = []
    t = col["t_s"]
    have_truth = "truth_theta_L_deg" in col and np.isfinite(col["truth_theta_L_deg"]).any()
    fig, axes = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
    for ax, angle in zip(axes, ("phi_L", "theta_L")):
        if have_truth:
            ax.plot(t, col[f"truth_{angle}_deg"], "k-", lw=1.2, label="truth")
        ax.plot(t, col[f"{angle}_deg"], "C0-", lw=0.8, label="forward")
        if f"smoothed_{angle}_deg" in col and np.isfinite(col[f"smoothed_{angle}_deg"]).any():
            ax.plot(t, col[f"smoothed_{angle}_deg"], "C3--", lw=0.8, label="smoothed")
        finish(ax, "t [s]" if angle == "theta_L" else "", f"{angle} [deg]")
    axes[0].set_title(f'Swing estimate of {os.path.basename(str(summary.get("log", "")))}')
    save(fig, out, "estimate_angles", pdf, written)
    if have_truth:
        fig, ax = plt.subplots(figsize=WIDE)
        for angle, c in (("phi_L", "C0"), ("theta_L", "C1")):
            ax.plot(t, col[f"{angle}_deg"] - col[f"truth_{angle}_deg"], c + "-", lw=0.8,
                    label=f"{angle} forward")
            if f"smoothed_{angle}_deg" in col:
                ax.plot(t, col[f"smoothed_{angle}_deg"] - col[f"truth_{angle}_deg"], c + "--",
                        lw=0.8, label=f"{angle} smoothed")
        finish(ax, "t [s]", "estimate - truth [deg]", "Error of the swing estimate")
        save(fig, out, "estimate_error", pdf, written)
    truth = summary.get("truth") or {}
    info = {"scenario": os.path.basename(str(summary.get("log", src))),
            "format": summary.get("format"), "estimated_samples": summary.get("estimated_samples"),
            "phi_rms_deg": truth.get("phi_rms_deg"), "theta_rms_deg": truth.get("theta_rms_deg"),
            "length_m": summary.get("length_m"), "restarts": summary.get("restarts")}
    return {"kind": "estimate", "info": info, "figures": written, "src": src}


def plot_target(src, out, pdf):
    if os.path.isfile(os.path.join(src, "analysis.json")):
        return plot_analysis(src, out, pdf)
    if os.path.isfile(os.path.join(src, "estimate.json")) and os.path.isfile(os.path.join(src, "estimate.csv")):
        return plot_estimate(src, out, pdf)
    if os.path.isfile(os.path.join(src, "runs.csv")) and os.path.isfile(os.path.join(src, "aggregate.json")):
        return plot_sweep(src, out, pdf)
    fd = load_json(os.path.join(out, "figdata.json"))
    written = []
    if os.path.isfile(os.path.join(src, "compare.json")):
        cmp = load_json(os.path.join(src, "compare.json"))
        runs = []
        if "runs" not in cmp and "modes" in cmp:  # slung before --controllers
            cmp["runs"] = [dict(r, label=r.get("mode")) for r in cmp["modes"]]
        for row in cmp.get("runs", []):
            label = str(row.get("label"))
            # a label is a folder below the compare folder, never outside it
            if os.path.isabs(label) or ".." in label.split("/"):
                raise InputError(f"{src}/compare.json: run label {label!r} is not a folder below it")
            d = os.path.join(src, label)
            runs.append((label, load_log(d), load_json(os.path.join(d, "summary.json"))))
        if not runs:
            raise InputError(f"{src}/compare.json: no runs")
        kind, info = "compare", cmp
        prefix = "compare_"
        if len({row.get("controller") for row in cmp["runs"]}) > 1:
            fig_benchmark(cmp["runs"], out, pdf, written, "compare_benchmark")
    else:
        summary = load_json(os.path.join(src, "summary.json"))
        runs = [(mode_label(summary), load_log(src), summary)]
        kind, info = "run", summary
        prefix = ""
    draw(src, fig_distance, runs, out, pdf, written, prefix + "fig05_distance")
    draw(src, fig_tracking_error, runs, out, pdf, written, prefix + "fig06_tracking_error")
    draw(src, fig_wind, runs, out, pdf, written, prefix + "fig07_wind_estimate")
    draw(src, fig_load_angles, runs, fd, out, pdf, written, prefix + "fig08_load_angles")
    draw(src, fig_estimate, runs, fd, out, pdf, written, prefix + "swing_estimate")
    draw(src, fig_reference_speed, runs, fd, out, pdf, written, prefix + "fig12_reference_speed")
    draw(src, fig_schedule, runs, out, pdf, written, prefix + "fig15_schedule")
    draw(src, fig_path, runs, out, pdf, written, prefix + "fig19_path_ne")
    draw(src, fig_reference_model, fd, out, pdf, written)
    draw(src, fig_shapers, fd, out, pdf, written)
    draw(src, fig_shaped_step, fd, out, pdf, written)
    draw(src, fig_sigmoid, fd, out, pdf, written)
    page = None
    if replay.available():
        dirs = [os.path.join(src, label) for label, _, _ in runs] if kind == "compare" else [src]
        try:
            page = replay.write_replay(out, str(info.get("scenario", src)),
                                       [(label, d, log) for (label, log, _), d in zip(runs, dirs)], write_atomically)
        except OSError:
            raise
        except Exception as e:  # noqa: BLE001 - data the page cannot show: no replay, said so
            print(f"slung plot: warning: {src}: no 3D replay ({one_line(e)})", file=sys.stderr)
    else:
        print(f"slung plot: warning: no 3D replay for {src}: three.js is missing ({replay.three_js_path()}; "
              "`make deps` installs it)", file=sys.stderr)
    return {"kind": kind, "info": info, "figures": written, "src": src, "replay": page}


# ---- the report ----------------------------------------------------------------------

def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def relative_url(path):
    """A relative path as a URL that can only be a relative path: each segment
    percent-encoded (a ':' in a folder's name would make "javascript:..." a scheme) and led
    by "./"."""
    from urllib.parse import quote
    return "./" + "/".join(quote(part, safe="") for part in path.split(os.sep))


def table(rows, keys):
    head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
    body = "".join("<tr>" + "".join(f"<td>{fmt(r.get(k))}</td>" for k in keys) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_index(out_root, results, version):
    parts = []
    for res in results:
        rel = os.path.relpath(res["src"], out_root) if os.path.isabs(out_root) else res["src"]
        title = html.escape(res["info"].get("scenario", rel))
        parts.append(f'<section><h2>{title} <small>({res["kind"]}: {html.escape(res["src"])})</small></h2>')
        if res.get("replay"):
            href = html.escape(relative_url(os.path.relpath(res["replay"], out_root)))
            parts.append(f'<p><a class="replay" href="{href}">3D replay</a> (the flight in 3D: time slider, '
                         'play and speed' + (', the runs side by side in sync' if res["kind"] == "compare" else '') +
                         ')</p>')
        if res["kind"] == "sweep":
            rows = []
            for name, g in res["aggregate"].get("groups", {}).items():
                row = {"group": name, "count": g.get("count")}
                for key in ("swing_residual_rms_deg", "tracking_error_mean_m", "swing_peak_deg"):
                    st = g["metrics"].get(key, {})
                    row[key + " p50"] = st.get("p50")
                    row[key + " p95"] = st.get("p95")
                rows.append(row)
            if rows:
                parts.append(table(rows, list(rows[0].keys())))
            scen = res["info"].get("scenario") or ""
        elif res["kind"] == "analysis":
            parts.append(table([res["info"]], list(res["info"].keys())))
            scen = os.path.join(res["src"], "scenario.yaml")
        elif res["kind"] == "estimate":
            parts.append(table([res["info"]], list(res["info"].keys())))
            scen = ""
        elif res["kind"] == "compare":
            keys = ["label"] + [k for k in res["info"]["runs"][0].keys() if k != "label"]
            parts.append(table(res["info"]["runs"], keys))
            scen = os.path.join(res["src"], res["info"]["runs"][0]["label"], "scenario.yaml")
        else:
            info = res["info"]
            keys = [k for k in info.keys() if not isinstance(info[k], (list, dict))]
            parts.append(table([info], keys))
            scen = os.path.join(res["src"], "scenario.yaml")
        try:
            with open(scen) as fh:
                parts.append("<details><summary>scenario parameters</summary><pre>" + html.escape(fh.read()) +
                             "</pre></details>")
        except OSError:
            pass
        parts.append('<div class="figs">')
        for path in res["figures"]:
            with open(path, "rb") as fh:
                data = base64.b64encode(fh.read()).decode()
            name = html.escape(os.path.basename(path))
            parts.append(f'<figure><img alt="{name}" src="data:image/png;base64,{data}"><figcaption>{name}</figcaption></figure>')
        parts.append("</div></section>")
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>slung results</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0; font-size: 0.85em; }}
td, th {{ border: 1px solid #bbb; padding: 2px 6px; text-align: right; }}
th {{ background: #eee; }}
.figs {{ display: flex; flex-wrap: wrap; gap: 8px; }}
figure {{ margin: 0; }} img {{ width: 560px; border: 1px solid #ddd; }}
figcaption {{ font-size: 0.75em; color: #666; }}
pre {{ background: #f6f6f6; padding: 0.5em; font-size: 0.8em; }}
</style></head>
<body data-images-loaded="pending">
<h1>slung results</h1>
<p>slung {html.escape(version)} &mdash; Klausen, Fossen, Johansen: <em>Nonlinear Control With Swing Damping of a
Multirotor UAV with Suspended Load</em>. NED frame, SI units. Every figure is embedded in this page.</p>
{''.join(parts)}
<script>
window.addEventListener('load', function () {{
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  document.body.setAttribute('data-images-loaded', ok + '/' + imgs.length);
}});
</script>
</body></html>
"""
    path = os.path.join(out_root, "index.html")

    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write(page)
    write_atomically(path, write)
    return path


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--pdf", action="store_true")
    ap.add_argument("--version", default="?")
    # each target as two arguments, never parsed out of one: a folder may be named G_d=0.4
    ap.add_argument("--target", nargs=2, action="append", required=True, metavar=("SRC", "FIGURE_DIR"))
    args = ap.parse_args(argv)
    results = []
    try:
        for src, out in args.target:
            results.append(plot_target(src, out, args.pdf))
        index = write_index(args.out, results, args.version)
    except InputError as e:
        print(f"slung plot: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a figure or the page could not be written (disk full, ...)
        print(f"slung plot: error: {e.filename or ''}: cannot write ({e.strerror or e})", file=sys.stderr)
        return 1
    except Exception as e:  # noqa: BLE001 - unusable data somewhere else: one line, not a traceback
        print(f"slung plot: error: {one_line(e)}", file=sys.stderr)
        return 2
    n = sum(len(r["figures"]) for r in results)
    print(f"wrote {n} figures and {index}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
