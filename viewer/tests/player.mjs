// Browser test of the player (playwright-core driving Debian's chromium): opens the player at
// the address given (a `manikin view` server or an exported HTML file), and checks that the
// canvas is not blank, that scrubbing the timeline changes the figure's pixels and moves the
// plots' cursor, that the display options change the picture, and that the plots are drawn.
//
//   node tests/player.mjs URL [SCREENSHOT_DIR]
//
// Prints one JSON line of what it measured; exits 1 with the reason when a check fails.
// CHROMIUM names the browser (default /usr/bin/chromium).
import { chromium } from "playwright-core";
import { mkdirSync } from "node:fs";
import { join } from "node:path";

const [url, shots] = process.argv.slice(2);
if (!url) {
  console.error("usage: node tests/player.mjs URL [SCREENSHOT_DIR]");
  process.exit(2);
}
const fail = (why) => {
  console.error(`player test failed: ${why}`);
  process.exitCode = 1;
  throw new Error(why);
};

/** Keeps a copy of the 3-D canvas's pixels in the page under `name`; returns its size and how
 * much of it differs from the background (the corner pixel's colour). */
async function snap(page, name) {
  return page.evaluate((name) => {
    const c = document.getElementById("view");
    const copy = document.createElement("canvas");
    copy.width = c.width;
    copy.height = c.height;
    const ctx = copy.getContext("2d");
    ctx.drawImage(c, 0, 0);
    const data = ctx.getImageData(0, 0, c.width, c.height).data;
    (window.__snaps ??= {})[name] = data;
    let differ = 0;
    const colours = new Set();
    for (let i = 0; i < data.length; i += 4) {
      const [r, g, b] = [data[i], data[i + 1], data[i + 2]];
      if (Math.abs(r - data[0]) + Math.abs(g - data[1]) + Math.abs(b - data[2]) > 24) differ++;
      colours.add((r >> 3) * 1024 + (g >> 3) * 32 + (b >> 3));
    }
    return { w: c.width, h: c.height, foreground: differ / (c.width * c.height), colours: colours.size };
  }, name);
}

/** How many pixels differ between two kept copies. */
async function changed(page, a, b) {
  return page.evaluate(
    ([a, b]) => {
      const x = window.__snaps[a];
      const y = window.__snaps[b];
      let n = 0;
      for (let i = 0; i < x.length; i += 4) {
        if (Math.abs(x[i] - y[i]) + Math.abs(x[i + 1] - y[i + 1]) + Math.abs(x[i + 2] - y[i + 2]) > 24) n++;
      }
      return n;
    },
    [a, b],
  );
}

const waitTime = (page, before) =>
  page.waitForFunction((b) => document.body.dataset.time !== b, before, { timeout: 10000 });

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
});
const out = {};
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  // A page opened from disk must work offline: any request off the disk fails the test.
  const offline = url.startsWith("file:");
  const remote = [];
  if (offline) {
    await page.route("**/*", (route) => {
      const u = route.request().url();
      if (u.startsWith("file:") || u.startsWith("data:") || u.startsWith("blob:")) return route.continue();
      remote.push(u);
      return route.abort();
    });
  }
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.state === "ready" || document.body.dataset.state === "error", null, {
    timeout: 60000,
  });
  if ((await page.evaluate(() => document.body.dataset.state)) !== "ready") {
    fail(`the player did not load: ${await page.textContent("#message")}`);
  }
  if (errors.length) fail(`page errors: ${errors.join("; ")}`);

  const s0 = await snap(page, "first");
  out.canvas = s0;
  out.hold_markers = Number(await page.evaluate(() => document.body.dataset.holdMarkers));
  out.holds_shown_at_start = Number(await page.evaluate(() => document.body.dataset.holds));
  if (s0.w < 200 || s0.h < 200) fail(`the canvas is ${s0.w}x${s0.h}`);
  if (s0.foreground < 0.02 || s0.colours < 20) fail(`the canvas looks blank: ${JSON.stringify(s0)}`);

  // Scrub the timeline to 60 % of the motion: the figure must move.
  const duration = Number(await page.getAttribute("#timeline", "max"));
  out.duration_s = duration;
  if (!(duration > 0)) fail(`the timeline has no duration (${duration})`);
  const cursorBefore = await page.$$eval(".timeline-cursor", (cs) => cs.map((c) => c.style.transform));
  let before = await page.evaluate(() => document.body.dataset.time);
  await page.fill("#timeline", String(duration * 0.6));
  await waitTime(page, before);
  await snap(page, "scrubbed");
  out.holds_shown_scrubbed = Number(await page.evaluate(() => document.body.dataset.holds));
  out.scrub_changed_pixels = await changed(page, "first", "scrubbed");
  if (out.scrub_changed_pixels < 200) fail(`scrubbing changed only ${out.scrub_changed_pixels} pixels`);
  const cursorAfter = await page.$$eval(".timeline-cursor", (cs) => cs.map((c) => c.style.transform));
  out.plot_cursors = cursorAfter.length;
  if (cursorAfter.length < 2) fail(`only ${cursorAfter.length} plot cursors`);
  if (cursorAfter.some((c, i) => c === cursorBefore[i])) fail("a plot's cursor did not follow the timeline");

  // The plots: uPlot canvases with something drawn on them.
  const plotInk = await page.$$eval("#plots canvas", (cs) =>
    cs.map((c) => {
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let ink = 0;
      for (let i = 3; i < d.length; i += 4) if (d[i] > 0) ink++;
      return ink / (c.width * c.height);
    }),
  );
  out.plots = plotInk.length;
  out.plot_ink = plotInk.map((x) => Number(x.toFixed(4)));
  if (plotInk.length < 2) fail(`${plotInk.length} plots drawn`);
  if (plotInk.some((x) => x < 0.002)) fail(`a plot is blank: ${out.plot_ink}`);

  // Display options change the picture.
  await page.check("#show-collision");
  await snap(page, "shapes");
  out.collision_shapes = Number(await page.evaluate(() => document.body.dataset.collisionShapes));
  out.collision_changed_pixels = await changed(page, "scrubbed", "shapes");
  if (out.collision_shapes < 1 || out.collision_changed_pixels < 100) fail(`collision shapes: ${JSON.stringify(out)}`);
  await page.uncheck("#show-collision");
  await page.check("#obstacles-transparent");
  await snap(page, "transparent");
  out.transparent_changed_pixels = await changed(page, "scrubbed", "transparent");
  if (out.transparent_changed_pixels < 100) fail(`transparency changed ${out.transparent_changed_pixels} pixels`);

  // Play for a moment: the time advances.
  await page.fill("#timeline", "0");
  before = await page.evaluate(() => document.body.dataset.time);
  await page.click("#play");
  await waitTime(page, before);
  await page.click("#play");
  out.played_to_s = Number(await page.evaluate(() => document.body.dataset.time));
  if (!(out.played_to_s > 0)) fail(`playing did not move the time forward (${out.played_to_s})`);

  // Play to the very end, then scrub back to 20 %: the figure shows the pose at 20 %, not the
  // start's (a finished animation used to snap back to its first frame on every later scrub).
  await page.uncheck("#obstacles-transparent");
  before = await page.evaluate(() => document.body.dataset.time);
  await page.fill("#timeline", "0");
  await waitTime(page, before);
  await snap(page, "start");
  await page.fill("#timeline", String(duration * 0.97));
  await page.click("#play");
  await page.waitForFunction((d) => Number(document.body.dataset.time) >= d - 1e-3, duration, {
    timeout: 60000,
  });
  await snap(page, "end");
  before = await page.evaluate(() => document.body.dataset.time);
  await page.fill("#timeline", String(duration * 0.2));
  await waitTime(page, before);
  await snap(page, "back");
  out.back_vs_start_pixels = await changed(page, "start", "back");
  out.back_vs_end_pixels = await changed(page, "end", "back");
  if (out.back_vs_start_pixels < 200) fail(`at 20 % after the end the figure is at its start pose`);
  if (out.back_vs_end_pixels < 200) fail(`at 20 % after the end the figure is at its end pose`);

  if (shots) {
    mkdirSync(shots, { recursive: true });
    await page.screenshot({ path: join(shots, "player.png") });
  }
  if (errors.length) fail(`page errors: ${errors.join("; ")}`);
  if (remote.length) fail(`the page asked the network for ${remote.join(", ")}`);
  out.offline = offline;
  console.log(JSON.stringify(out));
} catch (e) {
  if (!process.exitCode) {
    console.error(`player test failed: ${e.message}`);
    process.exitCode = 1;
  }
} finally {
  await browser.close();
}
