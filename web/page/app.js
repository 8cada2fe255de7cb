// holefill view: the page. Plain ES modules; talks to the JSON API of
// web/server.h through api.js, queues work through work.js, draws slices
// with slices.js. It follows the session: every answer's version is
// compared with the one shown, and a change made elsewhere (another tab)
// reloads the counts, the log and the slice. The selection, the slice of
// each axis and the zoom of each axis live in the address's #fragment, so a
// reload keeps them. window.viewer exposes a little state for the browser
// tests (tests/web/viewer_test.mjs).
import { api, listenToVersions } from './api.js';
import { enqueue, cancel, sayWith, ran, isBusy } from './work.js';
import * as slices from './slices.js';

const $ = (id) => document.getElementById(id);
const AXES = ['x', 'y', 'z'];
const BOUNDS = ['x0', 'x1', 'y0', 'y1', 'z0', 'z1'];
// A sweep of the whole volume is asked about first past this many voxels.
const CONFIRM_WHOLE_VOXELS = 4e6;

const S = slices.S;  // the shown state: info, axis, view, indices, selection
S.holesRevision = null;  // version the holes list was found at
S.meshRevision = null;   // version the mesh was made from
window.viewer = {
  ready: false, firstSliceMs: null, lastApplyMs: null, meshDrawn: false, poll: true, ran,
  get slicesDrawn() { return slices.stats.drawn; },
  get lastSliceMs() { return slices.stats.lastMs; },
  get selectionRect() { return slices.stats.selectionRect; },
  view: () => ({ zoom: S.zoom[S.axis].zoom, pan: [...S.zoom[S.axis].pan], axis: S.axis, index: S.index[S.axis] }),
  revision: () => S.info?.revision,
};

function status(text, isError = false) {
  const el = $('status');
  el.textContent = text;
  el.title = text;
  el.classList.toggle('error', isError);
}
sayWith(status);

const boxText = (b) => (b ? ` box=${b[0]}:${b[1]},${b[2]}:${b[3]},${b[4]}:${b[5]}` : ' (whole volume)');
const stepText = (e) => `${e.op}:${e.sweeps}${boxText(e.box)}`;

// ---------------------------------------------------------------- summary
function showSummary(info) {
  const moved = S.info && S.info.revision !== info.revision;
  S.info = info;
  for (const k of ['empty', 'unseen', 'seen']) {
    const el = $(`count-${k}`);
    const text = info.counts[k].toLocaleString('en');
    // A count that changed flashes, so a sweep's effect shows at a glance.
    if (el.textContent !== '-' && el.textContent !== text) {
      el.classList.remove('changed');
      void el.offsetWidth;  // restart the animation
      el.classList.add('changed');
    }
    el.textContent = text;
  }
  $('version').textContent = `version ${info.revision}${info.unsaved ? ' · unsaved edits' : ''}`;
  const last = info.undo_depth > 0 ? info.log[info.log.length - 1] : null;
  $('undo').disabled = !last;
  $('undo').textContent = last ? `undo ${last.op}` : 'undo';
  $('undo').title = last ? `undo ${stepText(last)} (Ctrl-Z)` : 'nothing to undo';
  $('redo').disabled = !info.redo_next;
  $('redo').textContent = info.redo_next ? `redo ${info.redo_next.op}` : 'redo';
  $('redo').title = info.redo_next ? `redo ${stepText(info.redo_next)} (Ctrl-Y)` : 'nothing to redo';
  const log = $('log');
  log.replaceChildren(...info.log.map((e) => {
    const li = document.createElement('li');
    li.textContent = `${stepText(e)}  (${e.voxels_changed} changed)`;
    return li;
  }));
  log.scrollTop = log.scrollHeight;
  markStale();
  slices.showLegend();
  return moved;
}

// Lists made from an older version say so.
function markStale() {
  const v = S.info.revision;
  const holesStale = S.holesRevision !== null && S.holesRevision !== v;
  $('holes').classList.toggle('stale', holesStale);
  $('holes-head').classList.toggle('stale', holesStale);
  if (holesStale) $('holes-head').dataset.stale = `found at version ${S.holesRevision}; the volume changed since: find again`;
  else delete $('holes-head').dataset.stale;
  const meshStale = S.meshRevision !== null && S.meshRevision !== v;
  $('mesh-report').classList.toggle('stale', meshStale);
  if (meshStale) $('mesh-report').dataset.stale = `made at version ${S.meshRevision}; the volume changed since: extract again`;
  else delete $('mesh-report').dataset.stale;
}

// Another client changed the volume: show what the server has now.
let refreshing = null;
async function refresh() {
  if (refreshing) return refreshing;
  refreshing = (async () => {
    try {
      const info = await api('/api/info');
      if (showSummary(info)) await slices.load();
    } finally {
      refreshing = null;
    }
  })();
  return refreshing;
}
listenToVersions((v) => {
  // Deferred: an answer that carries its own summary shows it first.
  setTimeout(() => { if (S.info && v !== S.info.revision) refresh().catch(() => {}); }, 0);
});

// ---------------------------------------------------------------- address
// #axis=z&view=types&i=X,Y,Z&sel=x0,x1,y0,y1,z0,z1&zx=ZOOM,PANX,PANY&...
// Written 100 ms after the last change (and when the page is left): a
// history entry per arrow key would cost time, and Chromium throttles more
// than 100 of them in 10 s.
let addressTimer = null;
function saveAddressSoon() {
  clearTimeout(addressTimer);
  addressTimer = setTimeout(saveAddress, 100);
}

function saveAddress() {
  clearTimeout(addressTimer);
  const p = new URLSearchParams();
  p.set('axis', S.axis);
  p.set('view', S.view);
  p.set('i', AXES.map((a) => S.index[a]).join(','));
  if (S.sel) p.set('sel', selBox(S.sel).join(','));
  for (const a of AXES) {
    const z = S.zoom[a];
    if (z && !z.fitted) p.set(`z${a}`, [z.zoom, ...z.pan].map((v) => +v.toFixed(3)).join(','));
  }
  history.replaceState(null, '', `${location.pathname}${location.search}#${p}`);
}
slices.onChange(saveAddressSoon);

function readAddress() {
  const p = new URLSearchParams(location.hash.slice(1));
  const d = S.info.dims;
  const restored = [];
  const ints = (text) => (text || '').split(',').map(Number);
  if (AXES.includes(p.get('axis'))) S.axis = p.get('axis');
  if (['types', 'normals', 'weights', 'distance'].includes(p.get('view'))) S.view = p.get('view');
  const i = ints(p.get('i'));
  if (i.length === 3 && i.every((v, k) => Number.isInteger(v) && v >= 0 && v < d[k])) {
    AXES.forEach((a, k) => { S.index[a] = i[k]; });
    restored.push(`slice ${S.axis} ${S.index[S.axis]}`);
  }
  const b = ints(p.get('sel'));
  if (b.length === 6 && !checkBox(b)) {
    S.sel = { lo: [b[0], b[2], b[4]], hi: [b[1], b[3], b[5]] };
    restored.push(`selection ${selText()}`);
  }
  for (const a of AXES) {
    const z = ints(p.get(`z${a}`));
    if (z.length === 3 && z.every(Number.isFinite) && z[0] > 0) S.zoom[a] = { zoom: z[0], pan: [z[1], z[2]], fitted: false };
  }
  return restored;
}

// ---------------------------------------------------------------- selection
const selBox = (sel) => [sel.lo[0], sel.hi[0], sel.lo[1], sel.hi[1], sel.lo[2], sel.hi[2]];
const selText = () => AXES.map((a, i) => `${a} ${S.sel.lo[i]}..${S.sel.hi[i]}`).join(', ');

// Why six numbers are not a box inside the volume, or null.
function checkBox(b) {
  const d = S.info.dims;
  for (let k = 0; k < 6; k++) {
    const n = d[k >> 1];
    if (!Number.isInteger(b[k])) return `${BOUNDS[k]} is not a whole number`;
    if (b[k] < 0 || b[k] >= n) return `${BOUNDS[k]} ${b[k]} is outside the volume's ${AXES[k >> 1]} 0..${n - 1}`;
  }
  for (let a = 0; a < 3; a++)
    if (b[2 * a] > b[2 * a + 1]) return `${BOUNDS[2 * a]} ${b[2 * a]} is above ${BOUNDS[2 * a + 1]} ${b[2 * a + 1]}`;
  return null;
}

function showSelection() {
  for (const [k, n] of BOUNDS.entries()) {
    $(`sel-${n}`).value = S.sel ? selBox(S.sel)[k] : '';
    $(`sel-${n}`).classList.remove('invalid');
  }
  S.selError = null;
  $('sel-text').classList.remove('error');
  $('sel-text').textContent = S.sel ? selText() : 'none: operators act on the whole volume';
  slices.draw();
  saveAddress();
}

// The six fields are taken exactly as typed: never reordered nor clipped
// (an empty one stands for the volume's own bound). Until they make a box
// inside the volume the operators refuse to run.
function selectionFromFields() {
  const values = BOUNDS.map((n) => $(`sel-${n}`).value.trim());
  if (values.every((v) => v === '')) { S.sel = null; showSelection(); return; }
  const d = S.info.dims;
  const b = values.map((v, k) => (v === '' ? (k & 1 ? d[k >> 1] - 1 : 0) : Number(v)));
  const problem = checkBox(b);
  for (const n of BOUNDS) $(`sel-${n}`).classList.toggle('invalid', !!problem && problem.includes(n));
  if (problem) {
    S.selError = problem;
    $('sel-text').textContent = `not a box: ${problem}`;
    $('sel-text').classList.add('error');
    return;
  }
  S.sel = { lo: [b[0], b[2], b[4]], hi: [b[1], b[3], b[5]] };
  showSelection();
}
slices.onSelect((lo, hi) => { S.sel = { lo, hi }; showSelection(); });

// Selects `box` grown by `grow` voxels (clamped to the volume) and shows
// the slice through its middle.
function selectBox(box, grow, what) {
  const d = S.info.dims;
  const c = (v, k) => Math.max(0, Math.min(d[k >> 1] - 1, v + (k & 1 ? grow : -grow)));
  const b = box.map(c);
  S.sel = { lo: [b[0], b[2], b[4]], hi: [b[1], b[3], b[5]] };
  showSelection();
  const a = AXES.indexOf(S.axis);
  slices.setIndex(Math.round((box[2 * a] + box[2 * a + 1]) / 2));
  status(`${what} selected: ${selText()}`);
}

// ---------------------------------------------------------------- holes
function findHoles() {
  enqueue('find holes', async (task) => {
    const r = await api(`/api/holes?limit=100&job=${task.job}`);
    S.holesRevision = r.revision;
    $('holes').replaceChildren(...r.holes.map((h) => {
      const li = document.createElement('li');
      const [x0, x1, y0, y1, z0, z1] = h.box;
      li.textContent = `#${h.id}: ${h.area_mm2.toFixed(1)} mm², box ${x0}:${x1},${y0}:${y1},${z0}:${z1}`;
      li.dataset.box = JSON.stringify(h.box);
      li.tabIndex = 0;
      li.addEventListener('click', () => selectBox(h.box, 1, `hole #${h.id} and its rim`));
      return li;
    }));
    const head = r.total > r.holes.length ? `the first ${r.holes.length} of ${r.total} holes, largest first`
      : `${r.total} hole(s), largest first`;
    $('holes-head').textContent = `${head} (version ${r.revision})`;
    markStale();
    status(head);
  }, { key: 'holes', long: true });
}

// ---------------------------------------------------------------- operators
// One button per row of the operator table (GET /api/operators), before
// the reach field.
async function makeOperatorButtons() {
  const { operators } = await api('/api/operators');
  const reach = $('diffuse-reach').closest('label');
  for (const o of operators) {
    const b = document.createElement('button');
    b.id = `op-${o.name}`;
    b.dataset.op = o.name;
    b.title = `${o.name}: ${o.help}`;
    b.textContent = o.name;
    b.addEventListener('click', () => applyOp(o.name, o.kind === 'diffusion'));
    $('ops').insertBefore(b, reach);
  }
}

function applyOp(op, diffusion) {
  const sweeps = diffusion ? parseInt($('diffuse-reach').value, 10) || 1 : 1;
  if (S.selError) { status(`${op} refused: the selection fields are not a box (${S.selError})`, true); return; }
  // The box of the click, not of the moment the task runs.
  const box = S.sel ? selBox(S.sel) : null;
  const d = S.info.dims;
  const voxels = d[0] * d[1] * d[2];
  if (!box && voxels > CONFIRM_WHOLE_VOXELS &&
      !confirm(`No selection: ${op} would sweep the whole volume (${voxels.toLocaleString('en')} voxels). Go on?`)) {
    status(`${op} not applied (the whole volume was not confirmed); select a box first`);
    return;
  }
  enqueue(`${op}${box ? '' : ' (whole volume)'}`, async (task) => {
    const t0 = performance.now();
    const r = await api('/api/apply', { method: 'POST', body: { op, sweeps, box, ...(diffusion ? { job: task.job } : {}) } });
    showSummary(r.summary);
    await slices.load();
    window.viewer.lastApplyMs = performance.now() - t0;
    const changed = r.applied.voxels_changed;
    status(changed ? `${stepText(r.applied)}: ${changed} voxels changed` :
      `${stepText(r.applied)} changed nothing; not added to the log or the undo history`);
  }, { long: diffusion });
}

function undoRedo(which) {
  enqueue(which, async () => {
    const shown = S.info.revision;
    let r;
    try {
      r = await api(`/api/${which}`, { method: 'POST', body: { revision: shown } });
    } catch (e) {
      if (!e.body?.conflict) throw e;
      await refresh();
      status(`${which} refused: another tab changed the volume (version ${shown} → ${S.info.revision}); ` +
             `this page shows it now, ${which} again to ${which} ${which === 'undo' ? S.info.log.at(-1)?.op || 'nothing' : S.info.redo_next?.op || 'nothing'}`, true);
      return;
    }
    showSummary(r.summary);
    await slices.load();
    status(r.step ? `${which === 'undo' ? 'undid' : 'redid'} ${stepText(r.step)}` : `nothing to ${which}`);
  });
}

// ---------------------------------------------------------------- saves
// Asks before replacing: the server refuses an existing target (409
// exists) unless the second request says overwrite.
async function withOverwrite(what, send) {
  try {
    return await send(false);
  } catch (e) {
    if (!e.body?.exists) throw e;
    if (!confirm(`${e.message} below the folder the viewer was started in. Replace it?`)) return null;
    return send(true);
  }
}

function saveStatus(text, isError = false) {
  $('save-status').textContent = text;
  $('save-status').classList.toggle('error', isError);
  status(text, isError);
}

function saveVolume() {
  const path = $('save-path').value;
  enqueue(`save ${path}`, async () => {
    try {
      const r = await withOverwrite(path, (overwrite) => api('/api/save', { method: 'POST', body: { path, overwrite } }));
      saveStatus(r ? `saved ${path}` : `not saved: ${path} was kept`);
      await refresh();
    } catch (e) {
      saveStatus(`save: ${e.message}`, true);
    }
  });
}

function saveSlices() {
  const path = $('slices-path').value;
  const { axis, view } = S;
  enqueue(`save slices in ${path}`, async (task) => {
    try {
      const r = await withOverwrite(path, (overwrite) => api('/api/save-slices', {
        method: 'POST', body: { path, axis, view, overwrite, job: task.job },
      }));
      saveStatus(r ? `saved ${r.files} slices along ${axis} in ${r.folder}/` : `not saved: the slices in ${path} were kept`);
    } catch (e) {
      saveStatus(`save slices: ${e.message}`, true);
    }
  }, { long: true });
}

// ---------------------------------------------------------------- 3D mesh
function extractMesh() {
  const fill = $('mesh-fill').value;
  enqueue(`extract ${fill}`, async (task) => {
    const r = await api('/api/mesh', { method: 'POST', body: { fill, job: task.job } });
    const rep = r.report;
    const genus = rep.genus === null ? 'n/a (not a manifold)' : rep.genus;
    S.meshRevision = r.revision;
    $('mesh-report').innerHTML =
      `${fill}: genus <b id="mesh-genus">${genus}</b>, components <b id="mesh-components">${rep.components}</b>, ` +
      `<b id="mesh-closed" class="${rep.closed ? '' : 'bad'}">${rep.closed ? 'closed' : 'open'}</b>` +
      `, ${rep.faces} faces, ${rep.boundary_edges} boundary edges (red), ${rep.boundary_loops} loops` +
      ` &middot; ${r.seconds.toFixed(2)} s, version ${r.revision}`;
    showHandles(fill, r.handles_removed, r.handles_kept || []);
    markStale();
    const bin = await api('/api/mesh.bin', { as: 'buffer' });
    const { showMesh } = await import('./mesh_view.js');
    try {
      showMesh($('mesh-view'), bin);
      window.viewer.meshDrawn = true;
      status(`mesh (${fill}): ${rep.faces} faces`);
    } catch (e) {
      status(`3D view: ${e.message}`, true);
    }
  }, { key: `mesh:${fill}`, long: true });
}

// The handle stage's repairs, then the handles it left with why, each a
// click away from its box in the slices.
function showHandles(fill, sites, kept) {
  $('handles-head').textContent = fill !== 'reconstruct' ? ''
    : `the handle stage removed ${sites.length} handle(s) and kept ${kept.length} located one(s)` +
      (sites.length + kept.length ? '; click one to select its box' : '');
  const item = (h, label, text) => {
    const li = document.createElement('li');
    const [x0, x1, y0, y1, z0, z1] = h.box;
    li.textContent = `${text}: loop ${h.loop_mm.toFixed(2)} mm, ${h.voxels} voxel(s), box ${x0}:${x1},${y0}:${y1},${z0}:${z1}`;
    li.dataset.box = JSON.stringify(h.box);
    li.tabIndex = 0;
    li.addEventListener('click', () => selectBox(h.box, 2, label));
    return li;
  };
  $('handles').replaceChildren(
    ...sites.map((h, i) => item(h, `handle ${i + 1} (${h.repair})`, `removed by ${h.repair}`)),
    ...kept.map((h, i) => item(h, `kept handle ${i + 1} (${h.reason})`, `kept (${h.reason}), cheaper repair ${h.repair}`)));
}

// ---------------------------------------------------------------- events
function wire() {
  const canvas = $('slice');
  // After a choice in a dropdown the keys go back to the slice.
  $('axis').addEventListener('change', (e) => { slices.setAxis(e.target.value); canvas.focus(); });
  $('view').addEventListener('change', (e) => { slices.setView(e.target.value); canvas.focus(); });
  slices.wire();
  document.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
    const step = { ArrowUp: 1, ArrowRight: 1, ArrowDown: -1, ArrowLeft: -1, PageUp: 10, PageDown: -10 }[e.key];
    if (step !== undefined) {
      e.preventDefault();
      slices.setIndex(S.index[S.axis] + step);
    } else if ((e.ctrlKey || e.metaKey) && e.key === 'z') {
      e.preventDefault();
      undoRedo('undo');
    } else if ((e.ctrlKey || e.metaKey) && (e.key === 'y' || e.key === 'Z')) {
      e.preventDefault();
      undoRedo('redo');
    }
  });
  for (const n of BOUNDS) $(`sel-${n}`).addEventListener('change', selectionFromFields);
  $('sel-clear').addEventListener('click', () => { S.sel = null; showSelection(); });
  $('undo').addEventListener('click', () => undoRedo('undo'));
  $('redo').addEventListener('click', () => undoRedo('redo'));
  $('save').addEventListener('click', saveVolume);
  $('save-slices').addEventListener('click', saveSlices);
  $('extract').addEventListener('click', extractMesh);
  $('find-holes').addEventListener('click', findHoles);
  $('cancel').addEventListener('click', cancel);
  // Leaving with edits that were never saved: the browser asks.
  window.addEventListener('beforeunload', (e) => {
    saveAddress();
    if (S.info?.unsaved) { e.preventDefault(); e.returnValue = ''; }
  });
  // Follows changes made elsewhere while idle; notices a stopped server.
  setInterval(() => { if (window.viewer.poll && !isBusy() && !document.hidden) refresh().catch(() => {}); }, 2000);
}

async function main() {
  wire();
  try {
    await makeOperatorButtons();
    const info = await api('/api/info');
    showSummary(info);
    const d = info.dims;
    $('volume-name').textContent = `${d[0]} × ${d[1]} × ${d[2]} voxels of ${info.voxel_size_mm.toPrecision(3)} mm`;
    for (const [k, a] of AXES.entries()) S.index[a] = Math.floor(d[k] / 2);
    const restored = readAddress();
    $('axis').value = S.axis;
    $('view').value = S.view;
    showSelection();
    slices.setAxis(S.axis);
    await slices.ready();
    window.viewer.ready = true;
    window.viewer.firstSliceMs = performance.now();
    status(restored.length ? `ready; kept from the address: ${restored.join('; ')}` : 'ready');
  } catch (e) {
    status(`cannot load the volume: ${e.message}`, true);
  }
}

main();
