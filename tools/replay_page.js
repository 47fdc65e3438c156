// The 3D replay of slung runs (tools/replay.py inlines this module, three.js and the data
// into one self-contained replay.html). One viewport per run, all on one clock and one
// camera: the UAV (attitude from the log), cable, load, their trails, the reference path,
// the waypoints, the air velocity at the UAV. NED is drawn in three.js's y-up frame as
// x = east, y = up (-down), z = south (-north): a proper rotation, so nothing is mirrored.
//
// window.slungReplay is the page's test hook: setTime(t) draws the frame at t at once;
// loadNed(i) / uavNed(i) give the positions drawn in viewport i; viewProjection(i) and
// viewport(i) give its camera and its rectangle in CSS pixels, so that a test can project
// the log's own positions and find them in a screenshot.

const DATA = JSON.parse(document.getElementById("slung-data").textContent);
const canvas = document.getElementById("view");
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setScissorTest(true);

const LOAD_COLOR = 0xff8800;  // the load, and nothing else, is this colour (the tests look for it)
const toThree = (n, e, d) => new THREE.Vector3(e, -d, -n);
// body FRD -> NED is R(yaw, pitch, roll) = Rz Ry Rx; NED -> three is M below; the UAV's
// object matrix is M R (det M = +1)
const M = new THREE.Matrix4().set(0, 1, 0, 0, 0, 0, -1, 0, -1, 0, 0, 0, 0, 0, 0, 1);

function basic(color, opts = {}) {
  return new THREE.MeshBasicMaterial(Object.assign({ color }, opts));
}
function line(points, color, opacity = 1) {
  const g = new THREE.BufferGeometry().setFromPoints(points);
  return new THREE.Line(g, new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity }));
}
function trail(flat, color) {
  const n = flat.length / 3;
  const pos = new Float32Array(flat.length);
  for (let k = 0; k < n; k++) {
    const v = toThree(flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]);
    pos[3 * k] = v.x; pos[3 * k + 1] = v.y; pos[3 * k + 2] = v.z;
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.BufferAttribute(pos, 3));
  g.setDrawRange(0, 1);
  return new THREE.Line(g, new THREE.LineBasicMaterial({ color }));
}

// the scene of one run
function buildRun(run) {
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf7f7f4);
  const grid = new THREE.GridHelper(200, 100, 0xbbbbbb, 0xdddddd);
  scene.add(grid);  // the ground, d = 0
  const ref = [];
  for (let k = 0; k < run.n; k++) ref.push(toThree(run.ref[3 * k], run.ref[3 * k + 1], run.ref[3 * k + 2]));
  scene.add(line(ref, 0x2e8b57, 0.6));  // the reference the controller was given
  for (const w of DATA.waypoints) {
    const s = new THREE.Mesh(new THREE.SphereGeometry(0.3, 16, 12), basic(0x2e8b57, { transparent: true, opacity: 0.5 }));
    s.position.copy(toThree(w[0], w[1], w[2]));
    scene.add(s);
  }
  const uavTrail = trail(run.p, 0x1f4e9c);
  const loadTrail = trail(run.load, 0xe8b36a);
  scene.add(uavTrail, loadTrail);
  const uav = new THREE.Group();
  uav.matrixAutoUpdate = false;
  const a = DATA.arm;  // arm length [m], body FRD: x forward, y right, z down
  uav.add(new THREE.Mesh(new THREE.BoxGeometry(2 * a, 0.06, 0.05), basic(0x222222)));
  uav.add(new THREE.Mesh(new THREE.BoxGeometry(0.06, 2 * a, 0.05), basic(0x222222)));
  const nose = new THREE.Mesh(new THREE.BoxGeometry(0.5 * a, 0.08, 0.08), basic(0xd62728));
  nose.position.set(0.75 * a, 0, 0);
  uav.add(nose);
  scene.add(uav);
  const cable = line([new THREE.Vector3(), new THREE.Vector3()], 0x444444);
  scene.add(cable);
  const load = new THREE.Mesh(new THREE.SphereGeometry(DATA.load_radius, 24, 16), basic(LOAD_COLOR));
  scene.add(load);
  const target = new THREE.Mesh(new THREE.SphereGeometry(0.12, 12, 8), basic(0x2e8b57));
  scene.add(target);
  const wind = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, 0x3366dd, 0.3, 0.15);
  scene.add(wind);
  return { run, scene, uav, uavTrail, loadTrail, cable, load, target, wind, frame: -1 };
}

const views = DATA.runs.map(buildRun);
const duration = Math.max(...DATA.runs.map((r) => r.t0 + (r.n - 1) * r.dt));
const camera = new THREE.PerspectiveCamera(45, 1, 0.1, 2000);
const orbit = { target: toThree(...DATA.center), distance: DATA.extent * 1.15 + 6, azimuth: -0.6, elevation: 0.5 };
let time = 0, playing = false, speed = 1, lastNow = null;

function frameAt(run, t) {
  return Math.max(0, Math.min(run.n - 1, Math.floor((t - run.t0) / run.dt + 1e-9)));
}
function vec(flat, k) { return [flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]]; }

function pose(v, t) {
  const run = v.run, k = frameAt(run, t);
  v.frame = k;
  const p = vec(run.p, k), l = vec(run.load, k), rpy = vec(run.rpy, k), air = vec(run.air, k);
  const R = new THREE.Matrix4().makeRotationFromEuler(new THREE.Euler(rpy[0], rpy[1], rpy[2], "ZYX"));
  v.uav.matrix.copy(M).multiply(R).setPosition(toThree(...p));
  v.uav.matrixWorldNeedsUpdate = true;
  v.load.position.copy(toThree(...l));
  const cp = v.cable.geometry.attributes.position;
  const P = toThree(...p), L = toThree(...l);
  cp.setXYZ(0, P.x, P.y, P.z); cp.setXYZ(1, L.x, L.y, L.z); cp.needsUpdate = true;
  v.target.position.copy(toThree(...vec(run.ref, k)));
  const speedAir = Math.hypot(...air);
  v.wind.visible = speedAir > 1e-6;
  if (v.wind.visible) {
    v.wind.position.copy(P);
    v.wind.setDirection(toThree(...air).normalize());
    v.wind.setLength(0.5 * speedAir + 0.3, 0.3, 0.15);
  }
  v.uavTrail.geometry.setDrawRange(0, k + 1);
  v.loadTrail.geometry.setDrawRange(0, k + 1);
}

function layout() {
  const n = views.length, cols = Math.ceil(Math.sqrt(n)), rows = Math.ceil(n / cols);
  const w = canvas.clientWidth, h = canvas.clientHeight;
  return views.map((_, i) => {
    const c = i % cols, r = Math.floor(i / cols);
    const vw = Math.floor(w / cols), vh = Math.floor(h / rows);
    return { x: c * vw, y: r * vh, width: vw, height: vh };  // CSS pixels from the top left
  });
}

function placeCamera(aspect) {
  const o = orbit, ce = Math.cos(o.elevation);
  camera.position.set(o.target.x + o.distance * ce * Math.sin(o.azimuth), o.target.y + o.distance * Math.sin(o.elevation),
                      o.target.z + o.distance * ce * Math.cos(o.azimuth));
  camera.aspect = aspect;
  camera.lookAt(o.target);
  camera.updateProjectionMatrix();
  camera.updateMatrixWorld();
}

const labels = [];
function render() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio()))
    renderer.setSize(w, h, false);
  const rects = layout();
  views.forEach((v, i) => {
    pose(v, time);
    const r = rects[i];
    renderer.setViewport(r.x, h - r.y - r.height, r.width, r.height);
    renderer.setScissor(r.x, h - r.y - r.height, r.width, r.height);
    placeCamera(r.width / r.height);
    renderer.render(v.scene, camera);
    const lab = labels[i];
    lab.style.left = r.x + 8 + "px"; lab.style.top = r.y + 30 + "px";
    lab.textContent = `${v.run.label}   swing ${v.run.swing[v.frame].toFixed(1)} deg`;
  });
  document.getElementById("clock").textContent = `t = ${time.toFixed(2)} s / ${duration.toFixed(1)} s`;
  document.getElementById("slider").value = String(time);
}

function setTime(t) {
  time = Math.max(0, Math.min(duration, t));
  render();
}

function tick(now) {
  if (playing) {
    if (lastNow !== null) setTime(time + speed * (now - lastNow) / 1000);
    if (time >= duration) { playing = false; document.getElementById("play").textContent = "play"; }
    lastNow = now;
  }
  requestAnimationFrame(tick);
}

// ---- controls ----------------------------------------------------------------------------
const overlay = document.getElementById("labels");
views.forEach(() => { const d = document.createElement("div"); d.className = "label"; overlay.appendChild(d); labels.push(d); });
const slider = document.getElementById("slider");
slider.max = String(duration);
slider.step = String(Math.min(...DATA.runs.map((r) => r.dt)));
slider.addEventListener("input", () => { playing = false; document.getElementById("play").textContent = "play"; setTime(Number(slider.value)); });
document.getElementById("play").addEventListener("click", (e) => {
  playing = !playing;
  if (playing && time >= duration) time = 0;
  lastNow = null;
  e.target.textContent = playing ? "pause" : "play";
});
document.getElementById("speed").addEventListener("change", (e) => { speed = Number(e.target.value); });
let drag = null;
canvas.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY }; canvas.setPointerCapture(e.pointerId); });
canvas.addEventListener("pointerup", () => { drag = null; });
canvas.addEventListener("pointermove", (e) => {
  if (!drag) return;
  orbit.azimuth -= (e.clientX - drag.x) * 0.008;
  orbit.elevation = Math.max(-0.2, Math.min(1.5, orbit.elevation + (e.clientY - drag.y) * 0.008));
  drag = { x: e.clientX, y: e.clientY };
  render();
});
canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  orbit.distance = Math.max(2, Math.min(500, orbit.distance * Math.exp(e.deltaY * 0.001)));
  render();
}, { passive: false });
window.addEventListener("resize", render);

window.slungReplay = {
  duration,
  runs: DATA.runs.map((r) => r.label),
  setTime(t) { playing = false; setTime(t); return views.map((v) => v.frame); },
  time: () => time,
  frame: (i) => views[i].frame,
  // what is drawn, read back from the scene's objects (three.js -> NED)
  loadNed: (i) => { const p = views[i].load.position; return [-p.z, p.x, -p.y]; },
  uavNed: (i) => { const p = new THREE.Vector3().setFromMatrixPosition(views[i].uav.matrix); return [-p.z, p.x, -p.y]; },
  // the airframe's body axes (x nose, y right, z down) as drawn, in NED
  uavAxesNed(i) {
    const m = views[i].uav.matrix, out = [];
    for (const axis of [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)]) {
      const w = axis.clone().transformDirection(m);
      out.push([-w.z, w.x, -w.y]);
    }
    return out;
  },
  viewport: (i) => layout()[i],
  viewProjection(i) {
    const r = layout()[i];
    placeCamera(r.width / r.height);
    return new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse).toArray();
  },
  ready: false,
};
setTime(0);
requestAnimationFrame(tick);
window.slungReplay.ready = true;
