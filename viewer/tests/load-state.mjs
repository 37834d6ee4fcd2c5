// Opens the player at URL in Debian's chromium (playwright-core) and prints, as one JSON line,
// whether it loaded (`ready`) or refused what it was given (`error`), with its message: the
// check of what the player itself refuses, for files that reach it without `manikin view`.
//
//   node tests/load-state.mjs URL
import { chromium } from "playwright-core";

const [url] = process.argv.slice(2);
if (!url) {
  console.error("usage: node tests/load-state.mjs URL");
  process.exit(2);
}
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
});
try {
  const page = await browser.newPage({ viewport: { width: 800, height: 600 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(
    () => document.body.dataset.state === "ready" || document.body.dataset.state === "error",
    null,
    { timeout: 60000 },
  );
  const state = await page.evaluate(() => document.body.dataset.state);
  const message = (await page.textContent("#message")) ?? "";
  console.log(JSON.stringify({ state, message, page_errors: errors }));
} finally {
  await browser.close();
}
