// Watches a live run as a person would (headless Chromium on the page, the stereo stream
// included) and prints what the page received: state messages/s and frames/s over the run.
// Usage: node watch.mjs URL SECONDS   (a measurement, not a test: docs/viewer.md)
import { chromium } from 'playwright-core';

const [url, seconds = '6'] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--use-gl=swiftshader', '--enable-unsafe-swiftshader',
         '--disable-dev-shm-usage'],
});
const page = await browser.newPage({ viewport: { width: 1400, height: 800 } });
await page.goto(url);
await page.waitForFunction(() => window.ulna && window.ulna.messages > 0, null, { timeout: 20000 });
const a = await page.evaluate(() => ({ m: window.ulna.messages, f: window.ulna.frames, now: performance.now() }));
await page.waitForTimeout(Number(seconds) * 1000);
const b = await page.evaluate(() => ({ m: window.ulna.messages, f: window.ulna.frames, now: performance.now() }));
const s = (b.now - a.now) / 1000;
console.log(JSON.stringify({ seconds: s, state_per_s: (b.m - a.m) / s, frames_per_s: (b.f - a.f) / s }));
await browser.close();
