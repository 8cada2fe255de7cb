// The README's and docs' pictures of the viewer, on a real volume:
//   build/holefill merge data/bunny/scans/bun.conf --voxel 0.5mm -o out/bunny.hfv
//   node scripts/viewer_screenshots.mjs build/holefill out/bunny.hfv docs/images
// writes viewer_bunny.png (a z slice, a typed selection, after one erode) and
// viewer_bunny_3d.png (the default mesh, what `holefill reconstruct` writes
// from the volume, with the handles its handle stage removed), both in a
// 1280 x 800 window.
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import path from 'node:path';

const require = createRequire(new URL('../web/package.json', import.meta.url));
const { chromium } = require('playwright-core');
const [binary, volume, outDir] = process.argv.slice(2).map((p) => path.resolve(p));

const server = spawn(binary, ['view', volume, '--port', '0'], { cwd: path.dirname(volume) });
let out = '';
const url = await new Promise((resolve) => server.stdout.on('data', (d) => {
  out += d;
  const m = out.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/);
  if (m) resolve(m[0]);
}));
const browser = await chromium.launch({ executablePath: process.env.HOLEFILL_CHROMIUM || '/usr/bin/chromium', headless: true,
                                        args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
const page = await browser.newPage({ viewport: { width: 1280, height: 800 }, bypassCSP: true });
await page.goto(url);
await page.waitForFunction(() => window.viewer.ready);
const waitDrawn = async (fn) => {
  const n = await page.evaluate(() => window.viewer.slicesDrawn);
  await fn();
  await page.waitForFunction((k) => window.viewer.slicesDrawn > k, n);
};
const dims = await page.evaluate(() => fetch('/api/info').then((r) => r.json()).then((j) => j.dims));
await waitDrawn(async () => { await page.fill('#index-value', String(Math.floor(dims[2] * 0.45))); await page.press('#index-value', 'Enter'); });
const box = { x0: Math.floor(dims[0] * 0.3), x1: Math.floor(dims[0] * 0.7), y0: Math.floor(dims[1] * 0.05), y1: Math.floor(dims[1] * 0.3) };
for (const [k, v] of Object.entries(box)) { await page.fill(`#sel-${k}`, String(v)); await page.press(`#sel-${k}`, 'Tab'); }
await waitDrawn(() => page.click('#op-erode'));
const mid = await page.locator('#slice').boundingBox();
await page.mouse.move(mid.x + mid.width * 0.5, mid.y + mid.height * 0.6);
await page.waitForTimeout(300);
await page.screenshot({ path: path.join(outDir, 'viewer_bunny.png') });
await page.selectOption('#mesh-fill', 'reconstruct');
await page.click('#extract');
await page.waitForFunction(() => window.viewer.meshDrawn, null, { timeout: 600000 });
await page.evaluate(() => document.getElementById('mesh-view').scrollIntoView());
await page.screenshot({ path: path.join(outDir, 'viewer_bunny_3d.png') });
await browser.close();
server.kill('SIGINT');
