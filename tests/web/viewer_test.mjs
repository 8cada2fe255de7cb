// End-to-end test of `holefill view` in a real browser: Debian's chromium,
// headless, driven by playwright-core (web/node_modules; no browser
// download). On a small synthetic torus it opens the page, steps through
// slices, switches views and axes, drags a selection, applies erode and
// checks the counts against the CLI, undoes and redoes, exports the recipe
// and replays it with `holefill ops --recipe` (byte-identical to the saved
// volume), saves every slice, opens the 3D view, and takes screenshots.
// The desk-tool behaviours (issue 26) are in viewer_desk_test.mjs.
//
// Usage: node viewer_test.mjs BINARY [SCREENSHOT_DIR]
// Exits 0 when every check passed; prints each check.
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { check, holefill, counts, pageCounts, waitFor, idle, startServer, launch, run, work, shots } from './harness.mjs';

function get(port, pathAndQuery, headers = {}) {
  return new Promise((resolve, reject) => {
    const req = http.request({ host: '127.0.0.1', port, path: pathAndQuery, headers }, (res) => {
      res.resume();
      res.on('end', () => resolve(res.statusCode));
    });
    req.on('error', reject);
    req.end();
  });
}

async function main() {
  // A torus seen from 4 views: it has UNSEEN pockets for erode to act on.
  holefill('synth', 'torus', '--views', '4', '--voxel', '0.05', '-o', 'vol.hfv');
  const before = counts('vol.hfv');

  const server = await startServer(['vol.hfv', '--port', '0']);
  const { url, port, token } = server;
  check(true, `server printed ${url.replace(token, '<token>')}`);

  // The door: no token, a wrong token, a foreign Host header.
  check(await get(port, '/') === 403, 'page without token: 403');
  check(await get(port, '/api/info?token=0000') === 403, 'wrong token: 403');
  check(await get(port, `/api/info?token=${token}`, { Host: 'attacker.example:80' }) === 403,
        'foreign Host header (DNS rebinding): 403');
  check(await get(port, `/api/info?token=${token}`) === 200, 'with token: 200');

  const browser = await launch();
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    // CSP violations and failed loads show as console errors.
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    await page.goto(url);
    await waitFor(page, () => window.viewer.ready, null, { timeout: 30000 });
    const firstSlice = await page.evaluate(() => window.viewer.firstSliceMs);
    console.log(`     (first slice drawn ${firstSlice.toFixed(0)} ms after navigation; timings are not asserted)`);
    const dims = await page.evaluate(() => window.viewer && fetch('/api/info').then((r) => r.json()).then((j) => j.dims));
    check(JSON.stringify(await pageCounts(page)) === JSON.stringify([before.empty, before.unseen, before.seen]),
          `page counts match holefill info (${before.empty} / ${before.unseen} / ${before.seen})`);

    // Slices: keys step, the field follows.
    const drawn = () => page.evaluate(() => window.viewer.slicesDrawn);
    const waitDrawn = async (n) => waitFor(page, (k) => window.viewer.slicesDrawn > k, n);
    const mid = Math.floor(dims[2] / 2);
    check(Number(await page.inputValue('#index-value')) === mid, `starts at the middle z slice ${mid}`);
    await page.click('#slice');
    for (let i = 0; i < 3; i++) await page.keyboard.press('ArrowUp');
    await page.keyboard.press('PageDown');
    await page.keyboard.press('ArrowDown');
    const expected = Math.max(0, mid + 3 - 10 - 1);
    await waitFor(page, (e) => Number(document.getElementById('index-value').value) === e, expected);
    check(true, `arrow keys and page down step to slice ${expected}`);
    await page.fill('#index-value', String(mid));
    await page.press('#index-value', 'Enter');

    for (const view of ['normals', 'weights', 'distance', 'types']) {
      const n = await drawn();
      await page.selectOption('#view', view);
      await waitDrawn(n);
      check(true, `view ${view} drawn`);
    }
    check((await page.textContent('#legend')).includes('EMPTY'), 'types legend shown');
    for (const axis of ['x', 'y', 'z']) {
      const n = await drawn();
      await page.selectOption('#axis', axis);
      await waitDrawn(n);
      const max = Number(await page.getAttribute('#index', 'max'));
      check(max === dims['xyz'.indexOf(axis)] - 1, `axis ${axis}: slider spans ${max + 1} slices`);
    }

    // Zoom (button, wheel about the cursor), pan (shift-drag), fit.
    const view0 = await page.evaluate(() => window.viewer.view());
    await page.click('#zoom-in');
    const view1 = await page.evaluate(() => window.viewer.view());
    check(Math.abs(view1.zoom / view0.zoom - 1.25) < 1e-9, `zoom button: x${(view1.zoom / view0.zoom).toFixed(2)}`);
    const cb = await page.locator('#slice').boundingBox();
    await page.mouse.move(cb.x + 100, cb.y + 100);
    await page.mouse.wheel(0, -100);
    await waitFor(page, (z) => window.viewer.view().zoom > z, view1.zoom);
    const wheeled = await page.evaluate(() => window.viewer.view());
    await page.keyboard.down('Shift');
    await page.mouse.down();
    await page.mouse.move(cb.x + 160, cb.y + 140, { steps: 4 });
    await page.mouse.up();
    await page.keyboard.up('Shift');
    const view2 = await page.evaluate(() => window.viewer.view());
    check(view2.zoom > view1.zoom, `wheel zooms to x${(view2.zoom / view0.zoom).toFixed(2)}`);
    check(Math.abs(view2.pan[0] - wheeled.pan[0] - 60) < 1e-6 && Math.abs(view2.pan[1] - wheeled.pan[1] - 40) < 1e-6 && view2.zoom === wheeled.zoom,
          `shift-drag pans by the drag (${view2.pan[0] - wheeled.pan[0]}, ${view2.pan[1] - wheeled.pan[1]})`);
    await page.click('#zoom-fit');
    const view3 = await page.evaluate(() => window.viewer.view());
    check(view3.zoom === view0.zoom && view3.pan[0] === view0.pan[0] && view3.pan[1] === view0.pan[1], 'fit restores the view');

    // Selection: a drag on the z slice sets x and y, and z spans the whole depth.
    const box = await page.locator('#slice').boundingBox();
    await page.mouse.move(box.x + box.width * 0.2, box.y + box.height * 0.15);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5, { steps: 5 });
    await page.mouse.move(box.x + box.width * 0.8, box.y + box.height * 0.85, { steps: 5 });
    await page.mouse.up();
    const sel = await page.evaluate(() => ['x0', 'x1', 'y0', 'y1', 'z0', 'z1'].map(
      (n) => Number(document.getElementById(`sel-${n}`).value)));
    check(sel[0] > 0 && sel[1] < dims[0] - 1 && sel[0] < sel[1] && sel[2] < sel[3],
          `drag selects x ${sel[0]}..${sel[1]}, y ${sel[2]}..${sel[3]}`);
    check(sel[4] === 0 && sel[5] === dims[2] - 1, `selection spans the whole z depth (${sel[4]}..${sel[5]})`);
    // Seen along x, the same selection is the rectangle of its y and z bounds.
    let n0 = await drawn();
    await page.selectOption('#axis', 'x');
    await waitDrawn(n0);
    const rect = await page.evaluate(() => window.viewer.selectionRect);
    // The 2-pixel stroke is blended where it falls between pixels: look at
    // the three rows around the top edge for one that is clearly yellow.
    const pixels = await page.evaluate(({ x, y }) => {
      const ctx = document.getElementById('slice').getContext('2d');
      return [-1, 0, 1].map((d) => Array.from(ctx.getImageData(Math.round(x), Math.round(y) + d, 1, 1).data.slice(0, 3)));
    }, { x: (rect.x0 + rect.x1) / 2, y: rect.y0 });
    check(Math.abs((rect.x1 - rect.x0) / rect.zoom - (sel[3] - sel[2] + 1)) < 1e-6 &&
          Math.abs((rect.y1 - rect.y0) / rect.zoom - (sel[5] - sel[4] + 1)) < 1e-6 && rect.inside,
          'along x the selection is drawn as its y by z rectangle');
    check(pixels.some(([r, g, b]) => b < r - 80 && b < g - 60), `its edge is drawn in yellow (${pixels.join(' / ')})`);
    n0 = await drawn();
    await page.selectOption('#axis', 'z');
    await waitDrawn(n0);
    await page.mouse.move(box.x + box.width * 0.5, box.y + box.height * 0.5);
    await waitFor(page, () => document.getElementById('readout').textContent.includes('world'));
    check(/voxel \(\d+, \d+, \d+\)\s+world .* mm\s+(EMPTY|UNSEEN|SEEN)/.test(await page.textContent('#readout')),
          `readout: ${(await page.textContent('#readout')).split('\n')[0]}`);

    // Erode in the selection: counts as the CLI's in the same box.
    const boxArg = `${sel[0]}:${sel[1]},${sel[2]}:${sel[3]},${sel[4]}:${sel[5]}`;
    holefill('ops', 'vol.hfv', '-o', 'cli_eroded.hfv', '--ops', 'erode:1', '--box', boxArg);
    const after = counts('cli_eroded.hfv');
    check(after.unseen < before.unseen, `the CLI's erode in the box changes ${before.unseen - after.unseen} voxels`);
    let n = await drawn();
    await idle(page);
    await page.click('#op-erode');
    await waitDrawn(n);
    const applyMs = await page.evaluate(() => window.viewer.lastApplyMs);
    check(JSON.stringify(await pageCounts(page)) === JSON.stringify([after.empty, after.unseen, after.seen]),
          `erode: counts ${after.empty} / ${after.unseen} / ${after.seen}, as the CLI's (${applyMs.toFixed(0)} ms with the slice)`);
    if (shots) {
      fs.mkdirSync(shots, { recursive: true });
      await page.screenshot({ path: path.join(shots, 'viewer.png') });
    }
    await idle(page);
    await page.click('#undo');
    await waitFor(page, (u) => Number(document.getElementById('count-unseen').textContent.replaceAll(',', '')) === u, before.unseen);
    check(JSON.stringify(await pageCounts(page)) === JSON.stringify([before.empty, before.unseen, before.seen]),
          'undo: counts back to the original');
    await idle(page);
    await page.click('#redo');
    await waitFor(page, (u) => Number(document.getElementById('count-unseen').textContent.replaceAll(',', '')) === u, after.unseen);
    check(true, 'redo: counts as after erode again');
    await idle(page);
    // A second step on the whole volume, so that the recipe has two boxes.
    await page.click('#sel-clear');
    n = await drawn();
    await idle(page);
    await page.click('#op-dilate');
    await waitDrawn(n);
    check((await page.locator('#log li').count()) === 2, 'log lists two steps');

    // Export the recipe, save the volume, replay with the CLI: byte-identical.
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#export-recipe')]);
    await download.saveAs(path.join(work, 'recipe.txt'));
    const recipe = fs.readFileSync(path.join(work, 'recipe.txt'), 'utf8');
    check(recipe.includes(`erode:1 box=${boxArg}`) && /\ndilate:1\n/.test(recipe), 'recipe lists erode in the box, then dilate');
    await page.fill('#save-path', 'edited.hfv');
    await page.click('#save');
    await waitFor(page, () => document.getElementById('status').textContent.startsWith('saved edited.hfv'));
    holefill('ops', 'vol.hfv', '-o', 'replayed.hfv', '--recipe', 'recipe.txt');
    const same = Buffer.compare(fs.readFileSync(path.join(work, 'edited.hfv')),
                                fs.readFileSync(path.join(work, 'replayed.hfv'))) === 0;
    check(same, 'holefill ops --recipe replays the session to a byte-identical volume');
    await page.fill('#save-path', '../escape.hfv');
    await page.click('#save');
    await waitFor(page, () => document.getElementById('status').classList.contains('error'));
    check(!fs.existsSync(path.join(work, '..', 'escape.hfv')) && (await page.textContent('#status')).includes('..'),
          `a save outside the start folder is refused: ${await page.textContent('#status')}`);

    // Every slice of the current axis (z) as PNG.
    await page.fill('#slices-path', 'slices');
    await page.click('#save-slices');
    await waitFor(page, () => document.getElementById('status').textContent.startsWith('saved '));
    const pngs = fs.readdirSync(path.join(work, 'slices')).filter((f) => f.endsWith('.png'));
    check(pngs.length === dims[2], `saved ${pngs.length} slice PNGs (z has ${dims[2]})`);

    // The holes the cut closes, as `holefill holes` lists them for the same
    // volume (the page's is the one just saved); a click selects one's box.
    const cliHoles = JSON.parse(holefill('holes', 'edited.hfv', '--json', '-q')).holes.slice(0, 100);
    await page.click('#find-holes');
    await waitFor(page, () => /^\d+ hole\(s\), largest first$/.test(document.getElementById('status').textContent));
    const pageHoles = await page.$$eval('#holes li', (lis) => lis.map((li) => JSON.parse(li.dataset.box)));
    check(cliHoles.length > 0 && JSON.stringify(pageHoles) === JSON.stringify(cliHoles.map((h) => h.box_voxels)),
          `the page lists the ${pageHoles.length} hole(s) holefill holes finds, in the same order`);
    await page.click('#holes li:first-child');
    const holeSel = await page.evaluate(() => ['x0', 'x1', 'y0', 'y1', 'z0', 'z1'].map(
      (n) => Number(document.getElementById(`sel-${n}`).value)));
    const want = pageHoles[0].map((v, i) => Math.max(0, Math.min(dims[i >> 1] - 1, v + (i & 1 ? 1 : -1))));
    check(JSON.stringify(holeSel) === JSON.stringify(want), `a click selects the hole box and its rim: ${holeSel}`);

    // Normal-guided diffusion (reach 4, the page's default) in that box:
    // counts as the CLI's in the same box; then undone.
    const holeBox = `${holeSel[0]}:${holeSel[1]},${holeSel[2]}:${holeSel[3]},${holeSel[4]}:${holeSel[5]}`;
    holefill('ops', 'edited.hfv', '-o', 'cli_diffused.hfv', '--ops', 'diffuse-normal:4', '--box', holeBox);
    const diffused = counts('cli_diffused.hfv');
    const undiffused = await pageCounts(page);
    n = await drawn();
    await idle(page);
    await page.click('#op-diffuse-normal');
    await waitDrawn(n);
    check(diffused.seen > undiffused[2] &&
          JSON.stringify(await pageCounts(page)) === JSON.stringify([diffused.empty, diffused.unseen, diffused.seen]),
          `diffuse-normal:4 in the hole's box: ${diffused.seen - undiffused[2]} voxels given a distance, as the CLI's`);
    await idle(page);
    await page.click('#undo');
    await waitFor(page, (u) => Number(document.getElementById('count-unseen').textContent.replaceAll(',', '')) === u,
                  undiffused[1]);

    // The 3D view (VRIP's rule here; the default, reconstruct's mesh, is
    // checked in viewer_desk_test.mjs).
    await page.selectOption('#mesh-fill', 'vrip');
    await idle(page);
    await page.click('#extract');
    await waitFor(page, () => window.viewer.meshDrawn || document.getElementById('status').classList.contains('error'),
                               null, { timeout: 30000 });
    check(await page.evaluate(() => window.viewer.meshDrawn), `3D view drawn (${await page.textContent('#status')})`);
    const genus = await page.textContent('#mesh-genus');
    check(genus === '1' && (await page.textContent('#mesh-closed')) === 'closed', `vrip mesh: genus ${genus}, closed`);
    await page.selectOption('#mesh-fill', 'none');
    await page.evaluate(() => { window.viewer.meshDrawn = false; });
    await idle(page);
    await page.click('#extract');
    await waitFor(page, () => window.viewer.meshDrawn, null, { timeout: 30000 });
    check((await page.textContent('#mesh-closed')) === 'open', 'fill none: the mesh is open (its boundary edges in red)');
    // Rotate it with the mouse.
    const mv = await page.locator('#mesh-view canvas').boundingBox();
    await page.mouse.move(mv.x + mv.width / 2, mv.y + mv.height / 2);
    await page.mouse.down();
    await page.mouse.move(mv.x + mv.width / 2 + 60, mv.y + mv.height / 2 + 30, { steps: 6 });
    await page.mouse.up();
    if (shots) await page.screenshot({ path: path.join(shots, 'viewer-3d.png') });
    // One 400 is expected: the refused save outside the start folder.
    const unexpected = errors.filter((e) => !e.includes('status of 400'));
    check(unexpected.length === 0 && errors.length === 1,
          `no errors on the page or its console but the refused save's 400${unexpected.length ? ': ' + unexpected.join('; ') : ''}`);
  } finally {
    await browser.close();
  }

  server.proc.kill('SIGINT');
  const { code } = await server.exited;
  check(code === 0 && server.out.includes('stopped'), `Ctrl-C stops the server cleanly (exit ${code})`);
}

run(main, 170);
