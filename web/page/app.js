// holefill view: the page. Plain ES module; talks to the JSON API of
// web/server.h. State lives in `S`; window.viewer exposes a little of it
// for the browser tests (tests/web/viewer_test.mjs).
const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.search).get('token') || '';
const AXES = ['x', 'y', 'z'];
// In-plane axes of a slice along each axis (slice.h: u to the right, v up).
const PLANE = { x: [1, 2], y: [0, 2], z: [0, 1] };

const S = {
  info: null,          // the last summary from the server
  axis: 'z',
  view: 'types',
  index: 0,
  bitmap: null,        // the slice image, one pixel a voxel
  zoom: 1,             // canvas pixels per voxel
  pan: [0, 0],         // canvas position of the slice's top-left corner
  sel: null,           // {lo: [x0, y0, z0], hi: [x1, y1, z1]} or null
  drag: null,          // {kind: 'select'|'pan', ...}
  request: 0,          // slice requests sent; older answers are dropped
  busy: false,
};
window.viewer = {
  ready: false, firstSliceMs: null, slicesDrawn: 0, lastApplyMs: null, meshDrawn: false,
  view: () => ({ zoom: S.zoom, pan: [...S.pan], axis: S.axis, index: S.index }),
};

async function api(path, { method = 'GET', body, as = 'json' } = {}) {
  const res = await fetch(path, {
    method,
    headers: { 'X-Holefill-Token': token, ...(body ? { 'Content-Type': 'application/json' } : {}) },
    body: body ? JSON.stringify(body) : undefined,
  });
  if (!res.ok) {
    let message = `HTTP ${res.status}`;
    try { message = (await res.json()).error || message; } catch { /* not JSON */ }
    throw new Error(message);
  }
  return as === 'json' ? res.json() : as === 'blob' ? res.blob() : as === 'text' ? res.text() : res.arrayBuffer();
}

function status(text, isError = false) {
  const el = $('status');
  el.textContent = text;
  el.classList.toggle('error', isError);
}

function dims() { return S.info.dims; }
function axisIndex() { return AXES.indexOf(S.axis); }
function sliceSize() {
  const [u, v] = PLANE[S.axis];
  return [dims()[u], dims()[v]];
}

// ---------------------------------------------------------------- summary
function showSummary(info) {
  S.info = info;
  const c = info.counts;
  for (const k of ['empty', 'unseen', 'seen']) {
    const el = $(`count-${k}`);
    const text = c[k].toLocaleString('en');
    // A count that changed flashes, so a sweep's effect shows at a glance.
    if (el.textContent !== '-' && el.textContent !== text) {
      el.classList.remove('changed');
      void el.offsetWidth;  // restart the animation
      el.classList.add('changed');
    }
    el.textContent = text;
  }
  $('undo').disabled = info.undo_depth === 0;
  $('redo').disabled = info.redo_depth === 0;
  const log = $('log');
  log.replaceChildren(...info.log.map((e) => {
    const li = document.createElement('li');
    const box = e.box ? ` box=${e.box[0]}:${e.box[1]},${e.box[2]}:${e.box[3]},${e.box[4]}:${e.box[5]}` : '';
    li.textContent = `${e.op}:${e.sweeps}${box}  (${e.voxels_changed} changed)`;
    return li;
  }));
  log.scrollTop = log.scrollHeight;
  showLegend();
}

function showLegend() {
  const el = $('legend');
  if (!S.info) return;
  const html = {
    types: '<span class="swatch empty"></span>EMPTY <span class="swatch unseen"></span>UNSEEN <span class="swatch seen"></span>SEEN',
    normals: 'SEEN: normal as colour (n+1)/2, grey without a normal; others as types',
    weights: `weight 0 <span class="bar heat"></span> ${S.info.max_weight.toPrecision(3)} (the volume's largest)`,
    distance: 'inside &minus;4 <span class="bar distance"></span> +4 outside (voxels)',
  }[S.view];
  el.innerHTML = html;
}

// ---------------------------------------------------------------- slices
function setAxis(axis) {
  S.axis = axis;
  const n = dims()[axisIndex()];
  $('index').max = n - 1;
  $('index-value').max = n - 1;
  $('index-max').textContent = `/ ${n - 1}`;
  setIndex(Math.min(S.index, n - 1), false);
  fit();
  loadSlice();
}

function setIndex(i, load = true) {
  const n = dims()[axisIndex()];
  S.index = Math.max(0, Math.min(n - 1, i | 0));
  $('index').value = S.index;
  $('index-value').value = S.index;
  if (load) loadSlice();
}

async function loadSlice() {
  const id = ++S.request;
  const t0 = performance.now();
  try {
    const blob = await api(`/api/slice?axis=${S.axis}&index=${S.index}&view=${S.view}`, { as: 'blob' });
    const bitmap = await createImageBitmap(blob);
    if (id !== S.request) return;  // a newer slice was asked for
    S.bitmap = bitmap;
    draw();
    window.viewer.slicesDrawn++;
    window.viewer.lastSliceMs = performance.now() - t0;
    if (!window.viewer.ready) {
      window.viewer.ready = true;
      window.viewer.firstSliceMs = performance.now();
    }
  } catch (e) {
    status(`slice: ${e.message}`, true);
  }
}

function fit() {
  const canvas = $('slice');
  const [w, h] = sliceSize();
  S.zoom = Math.max(0.05, Math.min(canvas.width / w, canvas.height / h));
  S.pan = [(canvas.width - w * S.zoom) / 2, (canvas.height - h * S.zoom) / 2];
  draw();
}

function zoomAt(factor, cx, cy) {
  const z = Math.max(0.05, Math.min(256, S.zoom * factor));
  const f = z / S.zoom;
  S.pan = [cx - (cx - S.pan[0]) * f, cy - (cy - S.pan[1]) * f];
  S.zoom = z;
  draw();
}

// Canvas point to voxel (u, v) of the slice (v up), fractional.
function toVoxel(px, py) {
  const [, h] = sliceSize();
  const u = (px - S.pan[0]) / S.zoom;
  const row = (py - S.pan[1]) / S.zoom;
  return [u, h - row];
}

// Voxel (u, v) corner to canvas.
function toCanvas(u, v) {
  const [, h] = sliceSize();
  return [S.pan[0] + u * S.zoom, S.pan[1] + (h - v) * S.zoom];
}

function draw() {
  const canvas = $('slice');
  const ctx = canvas.getContext('2d');
  ctx.fillStyle = '#111';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (!S.bitmap) return;
  ctx.imageSmoothingEnabled = false;
  const [w, h] = sliceSize();
  ctx.drawImage(S.bitmap, S.pan[0], S.pan[1], w * S.zoom, h * S.zoom);
  if (S.sel) {
    // The selection's bounds on the two in-plane axes; solid if this slice
    // lies within its depth along the view axis, dashed if not.
    const [a, b] = PLANE[S.axis];
    const [x0, y0] = toCanvas(S.sel.lo[a], S.sel.hi[b] + 1);
    const [x1, y1] = toCanvas(S.sel.hi[a] + 1, S.sel.lo[b]);
    const k = axisIndex();
    const inside = S.index >= S.sel.lo[k] && S.index <= S.sel.hi[k];
    ctx.save();
    ctx.strokeStyle = '#ffd400';
    ctx.lineWidth = 2;
    if (!inside) ctx.setLineDash([6, 4]);
    ctx.fillStyle = inside ? 'rgba(255, 212, 0, 0.15)' : 'rgba(255, 212, 0, 0.05)';
    ctx.fillRect(x0, y0, x1 - x0, y1 - y0);
    ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
    ctx.restore();
    window.viewer.selectionRect = { x0, y0, x1, y1, zoom: S.zoom, inside };
  } else {
    window.viewer.selectionRect = null;
  }
  if (S.drag && S.drag.kind === 'select' && S.drag.moved) {
    ctx.save();
    ctx.strokeStyle = '#6aa0ff';
    ctx.setLineDash([4, 3]);
    const [sx, sy] = S.drag.start;
    ctx.strokeRect(sx, sy, S.drag.at[0] - sx, S.drag.at[1] - sy);
    ctx.restore();
  }
}

// ---------------------------------------------------------------- selection
function showSelection() {
  const names = ['x0', 'x1', 'y0', 'y1', 'z0', 'z1'];
  for (const [i, n] of names.entries()) {
    const axis = i >> 1;
    $(`sel-${n}`).value = S.sel ? (i & 1 ? S.sel.hi[axis] : S.sel.lo[axis]) : '';
  }
  $('sel-text').textContent = S.sel
    ? `${AXES.map((a, i) => `${a} ${S.sel.lo[i]}..${S.sel.hi[i]}`).join(', ')}`
    : 'none: operators act on the whole volume';
  draw();
}

function clampSelection(lo, hi) {
  const d = dims();
  const l = lo.map((v, i) => Math.max(0, Math.min(d[i] - 1, Math.min(v, hi[i]))));
  const h = hi.map((v, i) => Math.max(0, Math.min(d[i] - 1, Math.max(v, lo[i]))));
  return { lo: l, hi: h };
}

function selectionFromFields() {
  const read = (n) => $(`sel-${n}`).value;
  const values = ['x0', 'x1', 'y0', 'y1', 'z0', 'z1'].map(read);
  if (values.every((v) => v === '')) { S.sel = null; showSelection(); return; }
  const d = dims();
  const num = values.map((v, i) => (v === '' ? (i & 1 ? d[i >> 1] - 1 : 0) : parseInt(v, 10)));
  S.sel = clampSelection([num[0], num[2], num[4]], [num[1], num[3], num[5]]);
  showSelection();
}

// The thesis's rule (3.4): a rectangle sets the two in-plane axes; the
// selection spans the whole depth of the view axis.
function selectRectangle(p, q) {
  const [a, b] = PLANE[S.axis];
  const [u0, v0] = toVoxel(...p).map(Math.floor);
  const [u1, v1] = toVoxel(...q).map(Math.floor);
  const lo = [0, 0, 0];
  const hi = dims().map((n) => n - 1);
  lo[a] = Math.min(u0, u1); hi[a] = Math.max(u0, u1);
  lo[b] = Math.min(v0, v1); hi[b] = Math.max(v0, v1);
  const [w, h] = sliceSize();
  if (hi[a] < 0 || lo[a] >= w || hi[b] < 0 || lo[b] >= h) return;  // wholly outside the slice
  S.sel = clampSelection(lo, hi);
  showSelection();
}

// ---------------------------------------------------------------- holes
// The holes a minimum cut of the volume closes, largest first; a click
// selects a hole's box (one voxel more all round, so its rim is in) and
// shows the slice through its centre.
async function findHoles() {
  status('finding holes (one minimum cut)...');
  const r = await api('/api/holes');
  const list = $('holes');
  list.replaceChildren();
  for (const h of r.holes) {
    const li = document.createElement('li');
    const [x0, x1, y0, y1, z0, z1] = h.box;
    li.textContent = `#${h.id}: ${h.area_mm2.toFixed(1)} mm², box ${x0}:${x1},${y0}:${y1},${z0}:${z1}`;
    li.dataset.box = JSON.stringify(h.box);
    li.tabIndex = 0;
    li.addEventListener('click', () => {
      S.sel = clampSelection([x0 - 1, y0 - 1, z0 - 1], [x1 + 1, y1 + 1, z1 + 1]);
      showSelection();
      const a = axisIndex();
      setIndex(Math.round((h.box[2 * a] + h.box[2 * a + 1]) / 2));
      status(`hole #${h.id} selected`);
    });
    list.append(li);
  }
  status(`${r.holes.length} hole(s)`);
}

// ---------------------------------------------------------------- readout
let probeAt = '';
let probeBusy = false;
async function probe(px, py) {
  const [fu, fv] = toVoxel(px, py);
  const [u, v] = [Math.floor(fu), Math.floor(fv)];
  const [w, h] = sliceSize();
  if (u < 0 || v < 0 || u >= w || v >= h) { $('readout').textContent = 'voxel: -'; probeAt = ''; return; }
  const idx = [0, 0, 0];
  const [a, b] = PLANE[S.axis];
  idx[a] = u; idx[b] = v; idx[axisIndex()] = S.index;
  const key = idx.join(',');
  if (key === probeAt || probeBusy) return;
  probeAt = key;
  probeBusy = true;
  try {
    const p = await api(`/api/voxel?x=${idx[0]}&y=${idx[1]}&z=${idx[2]}`);
    const mm = p.world_mm.map((c) => c.toFixed(2)).join(', ');
    let text = `voxel (${p.index.join(', ')})  world (${mm}) mm  ${p.state}`;
    if (p.state === 'SEEN') {
      const n = p.normal ? `(${p.normal.map((c) => c.toFixed(2)).join(', ')})` : 'none';
      text += `\ndistance ${p.distance_voxels.toFixed(3)} voxels  weight ${p.weight.toFixed(3)}  normal ${n}`;
    }
    $('readout').textContent = text;
  } catch (e) {
    $('readout').textContent = `voxel: ${e.message}`;
  } finally {
    probeBusy = false;
  }
}

// ---------------------------------------------------------------- operators
async function run(label, fn) {
  if (S.busy) return;
  S.busy = true;
  document.body.classList.add('busy');
  try {
    await fn();
  } catch (e) {
    status(`${label}: ${e.message}`, true);
  } finally {
    S.busy = false;
    document.body.classList.remove('busy');
  }
}

function applyOp(op) {
  return run(op, async () => {
    const t0 = performance.now();
    const diffusion = op === 'diffuse' || op === 'diffuse-normal';
    const sweeps = diffusion ? parseInt($('diffuse-reach').value, 10) || 1 : 1;
    const box = S.sel ? [S.sel.lo[0], S.sel.hi[0], S.sel.lo[1], S.sel.hi[1], S.sel.lo[2], S.sel.hi[2]] : null;
    const r = await api('/api/apply', { method: 'POST', body: { op, sweeps, box } });
    showSummary(r.summary);
    await loadSlice();
    window.viewer.lastApplyMs = performance.now() - t0;
    status(`${op}: ${r.applied.voxels_changed} voxels changed${box ? ' in the selection' : ''}`);
  });
}

function history(which) {
  return run(which, async () => {
    const r = await api(`/api/${which}`, { method: 'POST' });
    showSummary(r.summary);
    await loadSlice();
    status(r.done ? `${which} done` : `nothing to ${which}`);
  });
}

async function saveVolume() {
  await run('save', async () => {
    const r = await api('/api/save', { method: 'POST', body: { path: $('save-path').value } });
    status(`saved ${$('save-path').value} (${r.saved})`);
  });
}

async function saveSlices() {
  await run('save slices', async () => {
    const bar = $('slices-progress');
    bar.hidden = false;
    bar.value = 0;
    const timer = setInterval(async () => {
      try { bar.value = (await api('/api/progress')).fraction; } catch { /* keep the last value */ }
    }, 250);
    try {
      const r = await api('/api/save-slices', {
        method: 'POST', body: { path: $('slices-path').value, axis: S.axis, view: S.view },
      });
      bar.value = 1;
      status(`saved ${r.files} slices along ${S.axis} in ${r.folder}/`);
    } finally {
      clearInterval(timer);
    }
  });
}

async function extractMesh() {
  await run('extract', async () => {
    status('extracting...');
    const fill = $('mesh-fill').value;
    const r = await api('/api/mesh', { method: 'POST', body: { fill } });
    const rep = r.report;
    const genus = rep.genus === null ? 'n/a (not a manifold)' : rep.genus;
    $('mesh-report').innerHTML =
      `genus <b id="mesh-genus">${genus}</b>, components <b id="mesh-components">${rep.components}</b>, ` +
      `<b id="mesh-closed" class="${rep.is_closed ? '' : 'bad'}">${rep.is_closed ? 'closed' : 'open'}</b>` +
      `, ${rep.faces} faces, ${rep.boundary_edges} boundary edges (red), ${rep.boundary_loops} loops` +
      ` &middot; ${r.seconds.toFixed(2)} s`;
    const bin = await api('/api/mesh.bin', { as: 'buffer' });
    const { showMesh } = await import('./mesh_view.js');
    try {
      showMesh($('mesh-view'), bin);
      window.viewer.meshDrawn = true;
      status(`mesh: ${rep.faces} faces`);
    } catch (e) {
      status(`3D view: ${e.message}`, true);
    }
  });
}

// ---------------------------------------------------------------- events
function wire() {
  const canvas = $('slice');
  $('axis').addEventListener('change', (e) => setAxis(e.target.value));
  $('view').addEventListener('change', (e) => { S.view = e.target.value; showLegend(); loadSlice(); });
  $('index').addEventListener('input', (e) => setIndex(parseInt(e.target.value, 10)));
  $('index-value').addEventListener('change', (e) => setIndex(parseInt(e.target.value, 10) || 0));
  $('zoom-in').addEventListener('click', () => zoomAt(1.25, canvas.width / 2, canvas.height / 2));
  $('zoom-out').addEventListener('click', () => zoomAt(0.8, canvas.width / 2, canvas.height / 2));
  $('zoom-fit').addEventListener('click', fit);
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    const r = canvas.getBoundingClientRect();
    zoomAt(e.deltaY < 0 ? 1.15 : 1 / 1.15, e.clientX - r.left, e.clientY - r.top);
  }, { passive: false });
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('mousedown', (e) => {
    canvas.focus();
    const r = canvas.getBoundingClientRect();
    const p = [e.clientX - r.left, e.clientY - r.top];
    if (e.button === 2 || e.button === 1 || e.shiftKey) {
      S.drag = { kind: 'pan', last: p };
    } else if (e.button === 0) {
      S.drag = { kind: 'select', start: p, at: p, moved: false };
    }
    e.preventDefault();
  });
  window.addEventListener('mousemove', (e) => {
    const r = canvas.getBoundingClientRect();
    const p = [e.clientX - r.left, e.clientY - r.top];
    if (S.drag?.kind === 'pan') {
      S.pan = [S.pan[0] + p[0] - S.drag.last[0], S.pan[1] + p[1] - S.drag.last[1]];
      S.drag.last = p;
      draw();
    } else if (S.drag?.kind === 'select') {
      S.drag.at = p;
      S.drag.moved ||= Math.hypot(p[0] - S.drag.start[0], p[1] - S.drag.start[1]) > 3;
      draw();
    }
    if (e.target === canvas) probe(...p);
  });
  window.addEventListener('mouseup', () => {
    const d = S.drag;
    S.drag = null;
    if (d?.kind === 'select' && d.moved) selectRectangle(d.start, d.at);
    else draw();
  });
  document.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
    const step = { ArrowUp: 1, ArrowRight: 1, ArrowDown: -1, ArrowLeft: -1, PageUp: 10, PageDown: -10 }[e.key];
    if (step !== undefined) {
      e.preventDefault();
      setIndex(S.index + step);
    } else if ((e.ctrlKey || e.metaKey) && e.key === 'z') {
      e.preventDefault();
      history('undo');
    } else if ((e.ctrlKey || e.metaKey) && (e.key === 'y' || e.key === 'Z')) {
      e.preventDefault();
      history('redo');
    }
  });
  for (const n of ['x0', 'x1', 'y0', 'y1', 'z0', 'z1']) $(`sel-${n}`).addEventListener('change', selectionFromFields);
  $('sel-clear').addEventListener('click', () => { S.sel = null; showSelection(); });
  for (const b of document.querySelectorAll('#ops button')) b.addEventListener('click', () => applyOp(b.dataset.op));
  $('undo').addEventListener('click', () => history('undo'));
  $('redo').addEventListener('click', () => history('redo'));
  $('save').addEventListener('click', saveVolume);
  $('save-slices').addEventListener('click', saveSlices);
  $('extract').addEventListener('click', extractMesh);
  $('find-holes').addEventListener('click', () => findHoles().catch((e) => status(e.message, true)));
}

async function main() {
  wire();
  try {
    const info = await api('/api/info');
    showSummary(info);
    const d = info.dims;
    $('volume-name').textContent = `${d[0]} × ${d[1]} × ${d[2]} voxels of ${info.voxel_size_mm.toPrecision(3)} mm`;
    S.index = Math.floor(d[2] / 2);
    setAxis('z');
    status('ready');
  } catch (e) {
    status(`cannot load the volume: ${e.message}`, true);
  }
}

main();
