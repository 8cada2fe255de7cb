// The viewer as a desk tool (issue 26), in headless chromium: typed boxes
// are the boxes applied and recorded; fast clicks all run, in order, and
// show while they wait; steps that change nothing take no undo level and
// undo says what it undoes; two tabs agree; a reload keeps the selection,
// the slices and the zooms; keys go to the slice after a dropdown; axes are
// labelled, a scale bar shown, the canvas follows the window; saves ask
// before replacing; edits never saved are mentioned on leaving and on
// Ctrl-C; a stopped server, a stale token and a missing token are said in
// words; boxes outside the volume get 400; the holes list stays within a
// 1280 x 800 window with everything else, says "first 100 of N", goes
// stale after an edit and runs once on a double click; the default 3D mesh
// is `holefill reconstruct`'s, with its removed handles a click away;
// whole-volume sweeps of a large volume are confirmed; long work shows
// progress and is cancelled.
//
// Usage: node viewer_desk_test.mjs BINARY [SCREENSHOT_DIR]
import fs from 'node:fs';
import path from 'node:path';
import { check, holefill, waitFor, idle, startServer, launch, run, work, shots, sleep } from './harness.mjs';

const W = 1280, H = 800;
const fields = (page) => page.evaluate(() => ['x0', 'x1', 'y0', 'y1', 'z0', 'z1'].map(
  (n) => document.getElementById(`sel-${n}`).value));
const statusOf = (page) => page.textContent('#status');
const logLength = (page) => page.locator('#log li').count();
const serverInfo = (page) => page.evaluate(() => fetch('/api/info').then((r) => r.json()));

async function typeBound(page, name, value) {
  await page.fill(`#sel-${name}`, String(value));
  await page.press(`#sel-${name}`, 'Tab');
}

// Answers the page's dialogs in order (true = accept) and records them; a
// beforeunload nobody planned for is accepted.
function dialogs(page) {
  const d = { seen: [], answers: [] };
  page.on('dialog', async (dialog) => {
    d.seen.push({ type: dialog.type(), message: dialog.message() });
    const yes = dialog.type() === 'beforeunload' ? true : d.answers.shift();
    if (yes) await dialog.accept(); else await dialog.dismiss();
  });
  return d;
}

async function openPage(context, url) {
  const page = await context.newPage();
  await page.goto(url);
  await waitFor(page, () => window.viewer.ready);
  return page;
}

// A box's SEEN shell (signed distance, positive outside) with EMPTY around
// and UNSEEN inside, and a 13 x 13 grid of one-voxel pinholes through its
// top: 169 holes for the cut to close.
function pinholeVolume() {
  const [nx, ny, nz] = [70, 70, 24];
  const lo = [6, 6, 4], hi = [63, 63, 17];
  const n = nx * ny * nz;
  const states = new Uint8Array(n), dist = new Float32Array(n), weight = new Float32Array(n);
  const pinhole = (x, y) => x >= 10 && x <= 58 && y >= 10 && y <= 58 && (x - 10) % 4 === 0 && (y - 10) % 4 === 0;
  for (let z = 0; z < nz; z++) for (let y = 0; y < ny; y++) for (let x = 0; x < nx; x++) {
    let out = 0, inside = -Infinity;
    for (const [a, p] of [x, y, z].entries()) {
      const d = Math.max(lo[a] - p, p - hi[a]);
      if (d > 0) out += d * d;
      inside = Math.max(inside, d);
    }
    const sd = out > 0 ? Math.sqrt(out) : inside;
    const k = x + nx * (y + ny * z);
    if (Math.abs(sd) <= 1.5 && !(pinhole(x, y) && z >= hi[2] - 2)) { states[k] = 2; dist[k] = sd; weight[k] = 1; } else states[k] = sd > 0 ? 0 : 1;
  }
  fs.writeFileSync(path.join(work, 'states.raw'), states);
  fs.writeFileSync(path.join(work, 'dist.raw'), Buffer.from(dist.buffer));
  fs.writeFileSync(path.join(work, 'weight.raw'), Buffer.from(weight.buffer));
  holefill('import-raw', '--dims', '70', '70', '24', '--states', 'states.raw', '--distance', 'dist.raw',
           '--weight', 'weight.raw', '--voxel', '1mm', '-o', 'pinholes.hfv');
}

async function torusDesk(browser) {
  holefill('synth', 'torus', '--views', '4', '--voxel', '0.05', '-o', 'vol.hfv');  // 64 x 64 x 23
  const server = await startServer(['vol.hfv', '--port', '0']);
  const context = await browser.newContext({ viewport: { width: W, height: H } });
  const page = await openPage(context, server.url);
  const asked = dialogs(page);

  // 2. Typed bounds are taken as typed: y0 above y1 is not reordered, the
  // operators refuse until the box is whole, and the recipe has that box.
  for (const [n, v] of [['x0', 4], ['x1', 40], ['y0', 4], ['y1', 33], ['z0', 2], ['z1', 20]]) await typeBound(page, n, v);
  await typeBound(page, 'y0', 40);
  check(JSON.stringify(await fields(page)) === JSON.stringify(['4', '40', '40', '33', '2', '20']) &&
        (await page.textContent('#sel-text')).includes('y0 40 is above y1 33'),
        `y0 typed above y1 stays as typed and is flagged: ${await page.textContent('#sel-text')}`);
  await page.click('#op-erode');
  check((await statusOf(page)).includes('erode refused') && (await logLength(page)) === 0,
        `an operator refuses a half-typed box: ${await statusOf(page)}`);
  await typeBound(page, 'y1', 50);
  await page.click('#op-erode');
  await idle(page);
  const recipe = await page.evaluate(() => fetch('/api/recipe').then((r) => r.text()));
  check(recipe.trim().endsWith('erode:1 box=4:40,40:50,2:20'), `the recipe records the typed box: ${recipe.trim().split('\n').pop()}`);

  // 3. Five fast clicks: all five run, in order, and wait visibly.
  const before = (await serverInfo(page)).log.length;
  const waiting = await page.evaluate(() => {
    const b = document.getElementById('op-dilate');
    for (let i = 0; i < 5; i++) b.click();
    return document.getElementById('work-text').textContent;
  });
  check(/running: dilate · waiting \(4\)/.test(waiting), `the queue shows while it waits: "${waiting}"`);
  await idle(page);
  const ran = await page.evaluate(() => window.viewer.ran.slice(-5));
  const after = await serverInfo(page);
  check(ran.every((t) => t.label === 'dilate' && t.ok) && after.log.length === before + 5 &&
        after.log.slice(-5).every((e) => e.op === 'dilate'),
        `five clicks in one go: five dilate sweeps applied in order (log ${before} -> ${after.log.length})`);

  // 7. A step that changes nothing takes no undo level and says so; undo
  // and redo say which step.
  for (const [n, v] of [['x0', 0], ['x1', 0], ['y0', 0], ['y1', 0], ['z0', 0], ['z1', 0]]) await typeBound(page, n, v);
  const revision = await page.evaluate(() => window.viewer.revision());
  await page.click('#op-erode');
  await idle(page);
  check((await statusOf(page)).includes('changed nothing') && (await logLength(page)) === before + 5 &&
        (await page.evaluate(() => window.viewer.revision())) === revision,
        `a no-op step is not logged: ${await statusOf(page)}`);
  check((await page.textContent('#undo')) === 'undo dilate', `the undo button names its step: ${await page.textContent('#undo')}`);
  await page.click('#undo');
  await idle(page);
  check((await statusOf(page)).startsWith('undid dilate:1 box=4:40,40:50,2:20') &&
        (await page.textContent('#redo')) === 'redo dilate', `undo says what it undid: ${await statusOf(page)}`);
  await page.click('#redo');
  await idle(page);
  check((await statusOf(page)).startsWith('redid dilate:1'), `redo says what it redid: ${await statusOf(page)}`);

  // 6. After a dropdown the arrow keys step the slice, not the dropdown.
  await page.focus('#view');
  await page.selectOption('#view', 'normals');
  const i0 = Number(await page.inputValue('#index-value'));
  await page.keyboard.press('ArrowUp');
  await waitFor(page, (i) => Number(document.getElementById('index-value').value) === i + 1, i0);
  check((await page.inputValue('#view')) === 'normals' && (await page.evaluate(() => document.activeElement.id)) === 'slice',
        'after the view dropdown, ArrowUp steps the slice and leaves the view alone');
  await page.selectOption('#view', 'types');

  // 8. Orientation: labels, scale, zoom and slice kept per axis, tooltips,
  // a canvas that follows the window.
  const labels = [await page.textContent('#axis-u'), await page.textContent('#axis-v')];
  check(labels[0].startsWith('x →') && labels[1].startsWith('↑ y'), `z slice axes labelled: ${labels.join(' / ')}`);
  const scale = await page.evaluate(() => [document.getElementById('scale-text').textContent,
    document.getElementById('scale-bar').getBoundingClientRect().width]);
  check(/^\d+(\.\d+)? (mm|µm)$/.test(scale[0]) && scale[1] > 10 && scale[1] <= 160, `scale bar: ${scale[0]} over ${scale[1]} px`);
  await page.click('#zoom-in');
  await page.click('#zoom-in');
  await page.fill('#index-value', '5');
  await page.press('#index-value', 'Enter');
  const zView = await page.evaluate(() => window.viewer.view());
  await page.selectOption('#axis', 'x');
  const xView = await page.evaluate(() => window.viewer.view());
  check(xView.index === 32 && xView.zoom !== zView.zoom && (await page.textContent('#axis-u')).startsWith('y →'),
        `axis x has its own slice (${xView.index}) and zoom (${xView.zoom.toFixed(2)}) and labels`);
  await page.selectOption('#axis', 'z');
  const zAgain = await page.evaluate(() => window.viewer.view());
  check(zAgain.index === 5 && zAgain.zoom === zView.zoom && zAgain.pan.join() === zView.pan.join(),
        `back on z: slice 5 and zoom x${zAgain.zoom.toFixed(2)} as left`);
  const titles = await page.$$eval('#ops button', (bs) => bs.map((b) => b.title));
  check(titles.length === 7 && titles.every((t) => t.length > 30), 'every operator has a tooltip saying what it does');
  const wide = await page.evaluate(() => document.getElementById('slice').width);
  await page.setViewportSize({ width: 1000, height: 700 });
  await waitFor(page, (w) => document.getElementById('slice').width < w, wide);
  const narrow = await page.evaluate(() => [document.getElementById('slice').width, document.getElementById('slice').height]);
  await page.setViewportSize({ width: W, height: H });
  await waitFor(page, (w) => document.getElementById('slice').width === w, wide);
  check(narrow[0] < wide, `the canvas follows the window: ${wide} px wide at ${W}, ${narrow[0]} x ${narrow[1]} at 1000 x 700`);

  // 5. A reload keeps the selection, the slices and the zooms (in the
  // address); 9. it asks first, as the edits are not saved.
  await typeBound(page, 'x0', 4); await typeBound(page, 'x1', 40); await typeBound(page, 'y0', 40);
  await typeBound(page, 'y1', 50); await typeBound(page, 'z0', 2); await typeBound(page, 'z1', 20);
  await page.reload();
  await waitFor(page, () => window.viewer.ready);
  const kept = await page.evaluate(() => window.viewer.view());
  check(JSON.stringify(await fields(page)) === JSON.stringify(['4', '40', '40', '50', '2', '20']) &&
        kept.index === 5 && Math.abs(kept.zoom - zView.zoom) < 1e-3 && (await statusOf(page)).includes('kept from the address'),
        `a reload keeps the selection, slice ${kept.index} and zoom: ${await statusOf(page)}`);
  check(asked.seen.some((d) => d.type === 'beforeunload'), 'leaving with unsaved edits asks first (beforeunload)');

  // 4. Two tabs: the second tab's step shows in the first, and the first's
  // undo, sent from a stale view, is refused and then undoes that step.
  const page2 = await openPage(context, page.url());
  dialogs(page2);
  await page.evaluate(() => { window.viewer.poll = false; });
  await page2.click('#op-erode');
  await idle(page2);
  await page.click('#undo');
  await idle(page);
  const refused = await statusOf(page);
  const server1 = await serverInfo(page);
  check(refused.includes('another tab') && (await logLength(page)) === server1.log.length && server1.log.at(-1).op === 'erode',
        `a stale tab's undo is refused and it follows the server: ${refused}`);
  await page.click('#undo');
  await idle(page);
  check((await statusOf(page)).startsWith('undid erode:1 box=4:40,40:50,2:20'), `then undo takes the other tab's step: ${await statusOf(page)}`);
  await page.evaluate(() => { window.viewer.poll = true; });
  const n = (await serverInfo(page)).log.length;
  await waitFor(page2, (k) => document.querySelectorAll('#log li').length === k, n, { timeout: 5000 });
  check(true, `the other tab follows within its 2 s poll (log ${n})`);
  await page2.close();

  // 11. A box outside the volume is refused with 400, not clipped.
  const outside = await page.evaluate(() => fetch('/api/apply', {
    method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ op: 'erode', box: [0, 64, 0, 5, 0, 5] }),
  }).then(async (r) => [r.status, (await r.json()).error]));
  check(outside[0] === 400 && outside[1].includes('x1 64 is outside'), `a box past the volume gets ${outside[0]}: ${outside[1]}`);

  // 9. Saves ask before replacing a file.
  await page.fill('#save-path', 'edited.hfv');
  await page.click('#save');
  await idle(page);
  const first = fs.readFileSync(path.join(work, 'edited.hfv'));
  check((await page.textContent('#version')).includes('unsaved') === false, 'after the save the version line has no "unsaved"');
  await page.click('#op-dilate');
  await idle(page);
  asked.answers.push(false);
  await page.click('#save');
  await idle(page);
  check(asked.seen.at(-1).type === 'confirm' && asked.seen.at(-1).message.includes('exists') &&
        fs.readFileSync(path.join(work, 'edited.hfv')).equals(first) && (await statusOf(page)).startsWith('not saved'),
        `a save onto a file asks (${asked.seen.at(-1).message}); no keeps it`);
  asked.answers.push(true);
  await page.click('#save');
  await idle(page);
  check(!fs.readFileSync(path.join(work, 'edited.hfv')).equals(first) && (await statusOf(page)) === 'saved edited.hfv',
        'yes replaces it');

  // 9. Words for a page opened without the token.
  const fresh = await browser.newContext();
  const bare = await fresh.newPage();
  await bare.goto(`http://127.0.0.1:${server.port}/`);
  const text = await bare.textContent('body');
  check(text.includes('Open that address') && !text.includes('{"error"'), 'without the token: a page in words, not JSON');
  await fresh.close();

  // 9. Ctrl-C with edits never saved says so; the page then says the
  // server stopped; a restarted server (new token) is named as such, and
  // the slice number stays with the picture.
  await page.click('#op-erode');
  await idle(page);
  server.proc.kill('SIGINT');
  await server.exited;
  check(server.err.includes('discarded'), `Ctrl-C with unsaved edits says so: ${server.err.trim().split('\n').pop()}`);
  await waitFor(page, () => !document.getElementById('banner').hidden, null, { timeout: 6000 });
  check((await page.textContent('#banner')).includes('was stopped (Ctrl-C'), `stopped server: ${await page.textContent('#banner')}`);
  const again = await startServer(['vol.hfv', '--port', String(server.port)]);
  await waitFor(page, () => document.getElementById('banner').textContent.includes('token'), null, { timeout: 6000 });
  const shown = Number(await page.inputValue('#index-value'));
  await page.click('#slice');
  await page.keyboard.press('ArrowUp');
  await waitFor(page, () => document.getElementById('status').textContent.includes('not shown'));
  check(Number(await page.inputValue('#index-value')) === shown, `stale token: "${await page.textContent('#banner')}"; the slice number stays ${shown}`);
  again.proc.kill('SIGINT');
  await again.exited;
  check(!again.err.includes('discarded'), 'Ctrl-C without edits says nothing of them');
  await context.close();
}

async function pinholeDesk(browser) {
  pinholeVolume();
  const server = await startServer(['pinholes.hfv', '--port', '0']);
  const context = await browser.newContext({ viewport: { width: W, height: H } });
  const page = await openPage(context, server.url);
  let holeRequests = 0;
  page.on('request', (r) => { if (r.url().includes('/api/holes')) holeRequests++; });
  await page.dblclick('#find-holes');
  await idle(page);
  const head = await page.textContent('#holes-head');
  check(head.startsWith('the first 100 of 169 holes') && (await page.locator('#holes li').count()) === 100,
        `holes list: "${head}"`);
  check(holeRequests === 1, `a double click runs one minimum cut (${holeRequests} request(s))`);
  // 1. Everything in one 1280 x 800 window with the holes list open.
  const boxes = {};
  for (const sel of ['#slice', '#ops-panel', '.counts', '#status', '#holes', '#undo', '#find-holes'])
    boxes[sel] = await page.locator(sel).boundingBox();
  const inside = Object.entries(boxes).every(([, b]) => b && b.x >= 0 && b.y >= 0 && b.x + b.width <= W && b.y + b.height <= H);
  const scrolls = await page.evaluate(() => [document.documentElement.scrollHeight, document.documentElement.clientHeight]);
  const fmt = (b) => `${Math.round(b.x)},${Math.round(b.y)} ${Math.round(b.width)}x${Math.round(b.height)}`;
  check(inside && scrolls[0] <= scrolls[1] && boxes['#holes'].height <= 160 && boxes['#slice'].width >= 600,
        `in ${W} x ${H}: ${Object.entries(boxes).map(([k, b]) => `${k} ${fmt(b)}`).join('; ')}`);
  if (shots) await page.screenshot({ path: path.join(shots, 'viewer_holes.png') });
  // Stale after an edit.
  await page.click('#holes li:first-child');
  await page.click('#op-dilate');
  await idle(page);
  check(await page.evaluate(() => document.getElementById('holes-head').classList.contains('stale')),
        `after an edit the list says it is stale: ${await page.getAttribute('#holes-head', 'data-stale')}`);
  server.proc.kill('SIGINT');
  await server.exited;
  await context.close();
}

async function reconstructDesk(browser) {
  // Scans of a small torus (its tunnel loop longer than the handle limit):
  // reconstruct removes a few one-voxel spurious handles and keeps genus 1.
  holefill('synth', 'torus', '--views', '26', '--voxel', '0.00012', '--scale', '0.003', '-o', 'small.hfv');
  holefill('extract', 'small.hfv', '-o', 'small.ply', '--fill', 'vrip');
  holefill('scan-sim', 'small.ply', '--views', '6', '-o', 'scans');
  const cli = JSON.parse(holefill('reconstruct', 'scans/scans.conf', '--voxel', '0.12mm', '-o', 'r.ply',
                                  '--explain-handles', '--json'));
  const server = await startServer(['scans/scans.conf', '--voxel', '0.12mm', '--port', '0']);
  const context = await browser.newContext({ viewport: { width: W, height: H } });
  const page = await openPage(context, server.url);
  check((await page.inputValue('#mesh-fill')) === 'reconstruct', 'the 3D view offers reconstruct\'s mesh first');
  await page.click('#extract');
  await idle(page);
  const genus = await page.textContent('#mesh-genus');
  const pieces = await page.textContent('#mesh-components');
  const removed = cli.handles.applied.length, kept = cli.handles.kept.length;
  check(genus === String(cli.topology.genus) && pieces === String(cli.topology.components),
        `the default mesh: genus ${genus} in ${pieces} piece(s), as holefill reconstruct (${cli.topology.genus}, ${cli.topology.components})`);
  check(removed > 0 && (await page.locator('#handles li').count()) === removed + kept,
        `the ${removed} handle(s) reconstruct removes and the ${kept} it keeps are listed: ${await page.textContent('#handles-head')}`);
  const box = JSON.parse(await page.getAttribute('#handles li:first-child', 'data-box'));
  await page.click('#handles li:first-child');
  const dims = (await serverInfo(page)).dims;
  const want = box.map((v, i) => String(Math.max(0, Math.min(dims[i >> 1] - 1, v + (i & 1 ? 2 : -2)))));
  const index = Number(await page.inputValue('#index-value'));
  check(JSON.stringify(await fields(page)) === JSON.stringify(want) && index === Math.round((box[4] + box[5]) / 2),
        `a click on a handle selects its box ${box} (+2) and shows z slice ${index}`);
  if (shots) await page.screenshot({ path: path.join(shots, 'viewer_handles.png') });
  server.proc.kill('SIGINT');
  await server.exited;
  await context.close();
}

async function largeDesk(browser) {
  // 40 M voxels: reconstruct takes seconds, time to click cancel (at 17 M
  // a genus-0 sphere's reconstruct could end before the click landed).
  holefill('synth', 'sphere', '--views', '6', '--voxel', '0.006', '-o', 'large.hfv');
  const server = await startServer(['large.hfv', '--port', '0']);
  const context = await browser.newContext({ viewport: { width: W, height: H } });
  const page = await openPage(context, server.url);
  const asked = dialogs(page);
  const dims = (await serverInfo(page)).dims;
  const voxels = dims[0] * dims[1] * dims[2];
  // 5. Without a selection, a sweep of a large volume asks first.
  asked.answers.push(false);
  await page.click('#op-erode');
  await idle(page);
  check(voxels > 4e6 && asked.seen.at(-1)?.message.includes('whole volume') && (await serverInfo(page)).revision === 0,
        `no: the whole ${voxels}-voxel volume is not swept (${asked.seen.at(-1)?.message})`);
  // 10. Long work shows progress and is cancelled.
  await page.click('#extract');
  await waitFor(page, () => /%/.test(document.getElementById('work-text').textContent), null, { timeout: 20000 });
  const progress = await page.textContent('#work-text');
  // A real click where the button is, without Playwright's wait for a
  // stable page (over a second on a loaded machine, longer than the job).
  await page.click('#cancel', { force: true });
  await idle(page);
  check((await statusOf(page)).includes('cancelled') && !(await page.evaluate(() => window.viewer.meshDrawn)),
        `extraction shows "${progress}" and is cancelled: ${await statusOf(page)}`);
  asked.answers.push(true);
  await page.click('#op-erode-all');
  await idle(page);
  const swept = (await serverInfo(page)).log;
  check(asked.seen.at(-1)?.message.includes('erode-all') && swept.length === 1 && swept[0].box === null,
        `yes: the whole volume is swept (${swept[0]?.voxels_changed} voxels changed)`);
  server.proc.kill('SIGINT');
  await server.exited;
  await context.close();
}

async function main() {
  const browser = await launch();
  try {
    await torusDesk(browser);
    await pinholeDesk(browser);
    await reconstructDesk(browser);
    await largeDesk(browser);
  } finally {
    await browser.close();
  }
  await sleep(0);
}

run(main, 280);
