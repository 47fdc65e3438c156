// Opens slung's replay.html in headless Chromium (Debian's, driven by playwright-core from
// npm), offline, and reports as JSON: console errors and page errors, and for each time
// asked: the frame drawn in each viewport, the load's drawn NED position, the viewport and
// its camera, and a screenshot. Usage: node replay_check.cjs WEB_DIR PAGE OUT_DIR T1 [T2 ...]
const path = require("path");
const [webDir, page, outDir, ...times] = process.argv.slice(2);
const { chromium } = require(path.resolve(webDir, "node_modules", "playwright-core"));

(async () => {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    args: ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
           "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
  });
  const context = await browser.newContext({ viewport: { width: 1200, height: 800 }, deviceScaleFactor: 1 });
  // nothing may come from the network: the page is self-contained
  const requests = [];
  await context.route("**/*", (route) => {
    const url = route.request().url();
    if (url.startsWith("file:") || url.startsWith("data:")) return route.continue();
    requests.push(url);
    return route.abort();
  });
  const p = await context.newPage();
  const errors = [], warnings = [];
  p.on("console", (m) => {
    if (m.type() === "error") errors.push(m.text());
    else if (m.type() === "warning") warnings.push(m.text());
  });
  p.on("pageerror", (e) => errors.push(String(e && e.message || e)));
  await p.goto("file://" + path.resolve(page));
  await p.waitForFunction(() => window.slungReplay && window.slungReplay.ready, null, { timeout: 60000 });
  const out = { errors, warnings, requests, runs: await p.evaluate(() => window.slungReplay.runs),
                duration: await p.evaluate(() => window.slungReplay.duration), shots: [] };
  for (const t of times) {
    const frames = await p.evaluate((t) => window.slungReplay.setTime(t), Number(t));
    const views = await p.evaluate(() => window.slungReplay.runs.map((_, i) => ({
      load: window.slungReplay.loadNed(i), uav: window.slungReplay.uavNed(i), frame: window.slungReplay.frame(i),
      axes: window.slungReplay.uavAxesNed(i),
      viewport: window.slungReplay.viewport(i), viewProjection: window.slungReplay.viewProjection(i) })));
    const file = path.join(outDir, `replay_t${t}.png`);
    await p.screenshot({ path: file });
    out.shots.push({ t: Number(t), frames, views, file,
                     clock: await p.evaluate(() => document.getElementById("clock").textContent) });
  }
  // the controls answer: play advances the clock
  await p.evaluate(() => window.slungReplay.setTime(0));
  await p.click("#play");
  await p.waitForTimeout(700);
  out.playedTo = await p.evaluate(() => window.slungReplay.time());
  await p.click("#play");
  await browser.close();
  process.stdout.write(JSON.stringify(out));
})().catch((e) => { process.stderr.write(String(e && e.stack || e) + "\n"); process.exit(1); });
