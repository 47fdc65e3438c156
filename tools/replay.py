"""The 3D replay page of `slung plot`: replay.html, self-contained (three.js, the page's
module tools/replay_page.js and the runs' data inlined), so it opens offline from a file.

three.js comes from npm (tools/web/package.json, installed by `make deps`); SLUNG_THREE_JS
names another copy of three.module.min.js. Without it the page is not written and
`slung plot` says so."""
import base64
import html
import json
import math
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
THREE_JS = os.path.join(HERE, "web", "node_modules", "three", "build", "three.module.min.js")
PAGE_JS = os.path.join(HERE, "replay_page.js")
FRAME_PERIOD = 0.02  # [s] the page's frames: at most 50 per second of flight
MAX_FRAMES = 30000   # per run (10 min at 50 Hz); longer runs get a longer frame period


def three_js_path():
    return os.environ.get("SLUNG_THREE_JS") or THREE_JS


def available():
    return os.path.isfile(three_js_path())


def _scenario(run_dir):
    import yaml  # Debian's python3-yaml
    with open(os.path.join(run_dir, "scenario.yaml")) as fh:
        return yaml.safe_load(fh)


def _flat(a, digits=4):
    # millimetres are plenty for the picture and keep the page small
    return [round(float(x), digits) for x in np.asarray(a).ravel()]


def run_data(label, run_dir, log):
    """One run's frames: UAV position, load position p + L n, reference, air, attitude."""
    scen = _scenario(run_dir)
    length = float(scen["load"]["length"])
    t = log["t_s"]
    dt = float(t[1] - t[0]) if len(t) > 1 else FRAME_PERIOD
    stride = max(1, int(round(FRAME_PERIOD / dt)), int(math.ceil(len(t) / MAX_FRAMES)))
    idx = np.arange(0, len(t), stride)
    p = np.column_stack([log[f"p_{a}_m"] for a in "ned"])[idx]
    phi, theta = log["phi_L_rad"][idx], log["theta_L_rad"][idx]
    n = np.column_stack([np.sin(theta), -np.sin(phi) * np.cos(theta), np.cos(phi) * np.cos(theta)])
    load = p + length * n
    ref = np.column_stack([log[f"r_{a}_m"] for a in "ned"])[idx]
    air = np.column_stack([log[f"air_{a}_mps"] for a in "ned"])[idx]
    rpy = np.column_stack([log["roll_rad"], log["pitch_rad"], log["yaw_rad"]])[idx]
    return {
        "label": label, "t0": float(t[0]), "dt": dt * stride, "n": int(len(idx)), "length": length,
        "p": _flat(p), "load": _flat(load), "ref": _flat(ref), "air": _flat(air, 3), "rpy": _flat(rpy, 5),
        "swing": _flat(log["swing_deg"][idx], 2), "mass": float(scen["vehicle"]["mass"]),
        "waypoints": scen.get("mission", {}).get("waypoints", []),
    }


def write_replay(out_dir, title, runs, write_atomically):
    """runs: [(label, run_dir, log)]; writes out_dir/replay.html and returns its path."""
    data = [run_data(label, d, log) for label, d, log in runs]
    pts = np.concatenate([np.reshape(r["p"], (-1, 3)) for r in data] + [np.reshape(r["load"], (-1, 3)) for r in data])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    page_data = {
        "title": title,
        "runs": [{k: v for k, v in r.items() if k not in ("waypoints", "mass")} for r in data],
        "waypoints": data[0]["waypoints"],
        "center": [float(x) for x in (lo + hi) / 2],
        "extent": float(np.max(hi - lo)),
        "arm": 0.275 * (data[0]["mass"] / 2.5) ** (1 / 3),
        "load_radius": 0.25,
    }
    with open(three_js_path(), "rb") as fh:
        three = base64.b64encode(fh.read()).decode()
    with open(PAGE_JS) as fh:
        module = fh.read()
    # JSON inside <script type="application/json">: no '<' may appear raw ("</script>" would
    # end the element, "<!--" would start the script-data escape state and the element would
    # never end), nor '>' or '&'; \u003c is the same string to JSON.parse
    payload = (json.dumps(page_data, separators=(",", ":")).replace("<", "\\u003c")
               .replace(">", "\\u003e").replace("&", "\\u0026")
               .replace("\u2028", "\\u2028").replace("\u2029", "\\u2029"))
    runs_text = ", ".join(html.escape(r["label"]) for r in data)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>slung replay: {html.escape(title)}</title>
<style>
html, body {{ margin: 0; height: 100%; font-family: sans-serif; color: #222; }}
#bar {{ position: fixed; left: 0; right: 0; bottom: 0; height: 44px; display: flex; gap: 10px; align-items: center;
        padding: 0 12px; background: #fff; border-top: 1px solid #ccc; font-size: 14px; }}
#slider {{ flex: 1; }}
#view {{ position: fixed; left: 0; top: 0; width: 100%; height: calc(100% - 45px); display: block; }}
#labels .label {{ position: fixed; font-size: 13px; background: rgba(255,255,255,0.8); padding: 2px 6px; }}
#title {{ position: fixed; left: 10px; right: 10px; top: 6px; font-size: 12px; color: #555; background: rgba(255,255,255,0.8); }}
</style></head>
<body>
<canvas id="view"></canvas>
<div id="labels"></div>
<div id="title">slung replay: {html.escape(title)} ({runs_text}) &mdash; drag to orbit, wheel to zoom.
UAV (black, red nose), cable, load (orange), trails, reference (green), waypoints, air velocity (blue)</div>
<div id="bar"><button id="play">play</button>
<label>speed <select id="speed"><option value="0.25">0.25x</option><option value="0.5">0.5x</option>
<option value="1" selected>1x</option><option value="2">2x</option><option value="5">5x</option>
<option value="10">10x</option></select></label>
<input id="slider" type="range" min="0" value="0"><span id="clock"></span></div>
<script id="slung-data" type="application/json">{payload}</script>
<script type="module">
import * as THREE from "data:text/javascript;base64,{three}";
{module}
</script>
</body></html>
"""
    path = os.path.join(out_dir, "replay.html")

    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write(page)
    write_atomically(path, write)
    return path
