// Page timings of `holefill view` in headless chromium (playwright-core
// from web/node_modules): time from navigation to the first slice drawn,
// one slice step (key press to redraw), and one erode click on a 64^3
// selection at the centre (request, sweep, refreshed slice, redraw).
// Usage: node bench/view/page_load.mjs build/holefill VOLUME.hfv
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import path from 'node:path';

const require = createRequire(new URL('../../web/package.json', import.meta.url));
const { chromium } = require('playwright-core');
const [binary, volume] = process.argv.slice(2).map((p) => path.resolve(p));

const server = spawn(binary, ['view', volume, '--port', '0'], { cwd: path.dirname(volume) });
let out = '';
const url = await new Promise((resolve) => server.stdout.on('data', (d) => {
  out += d;
  const m = out.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/);
  if (m) resolve(m[0]);
}));
const browser = await chromium.launch({ executablePath: process.env.HOLEFILL_CHROMIUM || '/usr/bin/chromium', headless: true,
                                        args: ['--no-sandbox'] });
const page = await browser.newPage({ viewport: { width: 1280, height: 800 }, bypassCSP: true });
const first = [];
for (let i = 0; i < 3; i++) {
  await page.goto(url);
  await page.waitForFunction(() => window.viewer.ready);
  first.push(await page.evaluate(() => window.viewer.firstSliceMs));
}
const steps = [];
await page.click('#slice');
for (let i = 0; i < 10; i++) {
  const n = await page.evaluate(() => window.viewer.slicesDrawn);
  const t0 = Date.now();
  await page.keyboard.press('ArrowUp');
  await page.waitForFunction((k) => window.viewer.slicesDrawn > k, n);
  steps.push(Date.now() - t0);
}
const dims = await page.evaluate(() => fetch('/api/info').then((r) => r.json()).then((j) => j.dims));
const c = dims.map((d) => Math.floor(d / 2));
const fields = { x0: c[0] - 32, x1: c[0] + 31, y0: c[1] - 32, y1: c[1] + 31, z0: c[2] - 32, z1: c[2] + 31 };
for (const [k, v] of Object.entries(fields)) {
  await page.fill(`#sel-${k}`, String(v));
  await page.press(`#sel-${k}`, 'Tab');
}
const applies = [];
for (let i = 0; i < 5; i++) {
  const n = await page.evaluate(() => window.viewer.slicesDrawn);
  await page.click('#op-erode');
  await page.waitForFunction((k) => window.viewer.slicesDrawn > k, n);
  applies.push(await page.evaluate(() => window.viewer.lastApplyMs));
}
const median = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];
console.log(`volume ${dims.join(' x ')}`);
console.log(`first slice drawn after navigation: ${first.map((t) => t.toFixed(0)).join(', ')} ms`);
console.log(`slice step (key to redraw), median of 10: ${median(steps)} ms`);
console.log(`erode click on 64^3 (request, sweep, slice, redraw), median of 5: ${median(applies).toFixed(0)} ms`);
await browser.close();
server.kill('SIGINT');
