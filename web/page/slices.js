// The slice picture: one PNG a slice (one pixel a voxel) scaled into a
// canvas that fills its panel and follows the window's size; each axis
// keeps its own slice index and its own zoom and pan; the in-plane axes are
// labelled and a scale bar gives millimetres. Drag to select (the thesis's
// rule, 3.4: the rectangle sets the two in-plane axes, the selection spans
// the view axis), shift- or right-drag to pan, wheel to zoom.
import { api } from './api.js';

const $ = (id) => document.getElementById(id);
const AXES = ['x', 'y', 'z'];
// In-plane axes of a slice along each axis (slice.h: u to the right, v up).
const PLANE = { x: [1, 2], y: [0, 2], z: [0, 1] };

export const S = {
  info: null,                   // the last summary from the server
  axis: 'z',
  view: 'types',
  index: { x: 0, y: 0, z: 0 },  // the slice shown along each axis
  zoom: { x: null, y: null, z: null },  // per axis {zoom: canvas px a voxel, pan: [px, px], fitted}
  sel: null,                    // {lo: [x0, y0, z0], hi: [x1, y1, z1]} or null
  selError: null,               // why the typed bounds are not a box, or null
};
export const stats = { drawn: 0, lastMs: null, selectionRect: null };

let bitmap = null;   // the slice drawn, with the axis and index it shows
let drag = null;     // {kind: 'select'|'pan', ...}
let request = 0;     // slice requests sent; older answers are dropped
let changed = () => {};
let selected = () => {};
let firstDrawn = null;
const firstSlice = new Promise((resolve) => { firstDrawn = resolve; });

export function onChange(fn) { changed = fn; }   // index, axis, view or zoom moved
export function onSelect(fn) { selected = fn; }  // fn(lo, hi) after a drag
export function ready() { return firstSlice; }

const dims = () => S.info.dims;
const axisIndex = () => AXES.indexOf(S.axis);
function sliceSize(axis = S.axis) {
  const [u, v] = PLANE[axis];
  return [dims()[u], dims()[v]];
}
const view = () => S.zoom[S.axis];

// ---------------------------------------------------------------- axis and index
export function setAxis(axis) {
  S.axis = axis;
  const n = dims()[axisIndex()];
  $('index').max = n - 1;
  $('index-value').max = n - 1;
  $('index-max').textContent = `/ ${n - 1}`;
  if (!S.zoom[axis]) fit();
  setIndex(S.index[axis]);
}

export function setView(v) {
  S.view = v;
  showLegend();
  load();
  changed();
}

export function setIndex(i) {
  const n = dims()[axisIndex()];
  S.index[S.axis] = Math.max(0, Math.min(n - 1, i | 0));
  showIndex(S.index[S.axis]);
  load();
  changed();
}

function showIndex(i) {
  $('index').value = i;
  $('index-value').value = i;
}

// Loads and draws the current slice. If it cannot be loaded, the index
// shown goes back to the slice still drawn, so number and picture agree.
export async function load() {
  const id = ++request;
  const t0 = performance.now();
  const want = { axis: S.axis, index: S.index[S.axis], view: S.view };
  try {
    const blob = await api(`/api/slice?axis=${want.axis}&index=${want.index}&view=${want.view}`, { as: 'blob' });
    const image = await createImageBitmap(blob);
    if (id !== request) return;  // a newer slice was asked for
    bitmap = { image, ...want };
    draw();
    stats.drawn++;
    stats.lastMs = performance.now() - t0;
    firstDrawn();
  } catch (e) {
    if (id !== request) return;
    if (bitmap && bitmap.axis === S.axis) {
      S.index[S.axis] = bitmap.index;
      showIndex(bitmap.index);
    }
    const el = $('status');
    el.textContent = `slice ${want.axis} ${want.index} not shown: ${e.message}`;
    el.classList.add('error');
  }
}

// ---------------------------------------------------------------- zoom
export function fit() {
  const canvas = $('slice');
  const [w, h] = sliceSize();
  const zoom = Math.max(0.05, Math.min(canvas.width / w, canvas.height / h));
  S.zoom[S.axis] = { zoom, pan: [(canvas.width - w * zoom) / 2, (canvas.height - h * zoom) / 2], fitted: true };
  draw();
  changed();
}

function zoomAt(factor, cx, cy) {
  const v = view();
  const z = Math.max(0.05, Math.min(256, v.zoom * factor));
  const f = z / v.zoom;
  S.zoom[S.axis] = { zoom: z, pan: [cx - (cx - v.pan[0]) * f, cy - (cy - v.pan[1]) * f], fitted: false };
  draw();
  changed();
}

// The canvas follows its panel; views that were fitted are fitted again.
function resize() {
  const wrap = $('canvas-wrap');
  const canvas = $('slice');
  const w = Math.max(100, Math.floor(wrap.clientWidth));
  const h = Math.max(100, Math.floor(wrap.clientHeight));
  if (canvas.width === w && canvas.height === h) return;
  canvas.width = w;
  canvas.height = h;
  if (!S.info) return;
  const axis = S.axis;
  for (const a of AXES) {
    if (!S.zoom[a]?.fitted) continue;
    S.axis = a;
    fit();
  }
  S.axis = axis;
  draw();
}

// ---------------------------------------------------------------- drawing
// Canvas point to voxel (u, v) of the slice (v up), fractional.
function toVoxel(px, py) {
  const [, h] = sliceSize();
  const v = view();
  return [(px - v.pan[0]) / v.zoom, h - (py - v.pan[1]) / v.zoom];
}

// Voxel (u, v) corner to canvas.
function toCanvas(u, v) {
  const [, h] = sliceSize();
  const z = view();
  return [z.pan[0] + u * z.zoom, z.pan[1] + (h - v) * z.zoom];
}

export function draw() {
  const canvas = $('slice');
  const ctx = canvas.getContext('2d');
  ctx.fillStyle = '#111';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (!S.info || !view()) return;
  drawOrientation();
  if (!bitmap || bitmap.axis !== S.axis) return;
  ctx.imageSmoothingEnabled = false;
  const [w, h] = sliceSize();
  const { zoom, pan } = view();
  ctx.drawImage(bitmap.image, pan[0], pan[1], w * zoom, h * zoom);
  stats.selectionRect = null;
  if (S.sel) {
    // The selection's bounds on the two in-plane axes; solid if this slice
    // lies within its depth along the view axis, dashed if not.
    const [a, b] = PLANE[S.axis];
    const [x0, y0] = toCanvas(S.sel.lo[a], S.sel.hi[b] + 1);
    const [x1, y1] = toCanvas(S.sel.hi[a] + 1, S.sel.lo[b]);
    const k = axisIndex();
    const inside = S.index[S.axis] >= S.sel.lo[k] && S.index[S.axis] <= S.sel.hi[k];
    ctx.save();
    ctx.strokeStyle = '#ffd400';
    ctx.lineWidth = 2;
    if (!inside) ctx.setLineDash([6, 4]);
    ctx.fillStyle = inside ? 'rgba(255, 212, 0, 0.15)' : 'rgba(255, 212, 0, 0.05)';
    ctx.fillRect(x0, y0, x1 - x0, y1 - y0);
    ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
    ctx.restore();
    stats.selectionRect = { x0, y0, x1, y1, zoom, inside };
  }
  if (drag?.kind === 'select' && drag.moved) {
    ctx.save();
    ctx.strokeStyle = '#6aa0ff';
    ctx.setLineDash([4, 3]);
    const [sx, sy] = drag.start;
    ctx.strokeRect(sx, sy, drag.at[0] - sx, drag.at[1] - sy);
    ctx.restore();
  }
}

// Axis names with their ranges, and a bar of a round number of millimetres.
function drawOrientation() {
  const [u, v] = PLANE[S.axis];
  const d = dims();
  $('axis-u').textContent = `${AXES[u]} → (0..${d[u] - 1})`;
  $('axis-v').textContent = `↑ ${AXES[v]} (0..${d[v] - 1})`;
  const mmPerPx = S.info.voxel_size_mm / view().zoom;
  let mm = 1e-3;
  for (const step of [1, 2, 5]) {  // the largest 1, 2 or 5 x 10^k fitting in 160 px
    for (let e = -3; e <= 6; e++) {
      const len = step * 10 ** e;
      if (len / mmPerPx <= 160 && len > mm) mm = len;
    }
  }
  $('scale-bar').style.width = `${Math.round(mm / mmPerPx)}px`;
  $('scale-text').textContent = mm >= 1 ? `${+mm.toPrecision(3)} mm` : `${+(mm * 1000).toPrecision(3)} µm`;
}

export function showLegend() {
  if (!S.info) return;
  $('legend').innerHTML = {
    types: '<span class="swatch empty"></span>EMPTY <span class="swatch unseen"></span>UNSEEN <span class="swatch seen"></span>SEEN',
    normals: 'SEEN: normal as colour (n+1)/2, grey without a normal; others as types',
    weights: `weight 0 <span class="bar heat"></span> ${S.info.max_weight.toPrecision(3)} (the volume's largest)`,
    distance: 'inside &minus;4 <span class="bar distance"></span> +4 outside (voxels)',
  }[S.view];
}

// ---------------------------------------------------------------- mouse
function selectRectangle(p, q) {
  const [a, b] = PLANE[S.axis];
  const [u0, v0] = toVoxel(...p).map(Math.floor);
  const [u1, v1] = toVoxel(...q).map(Math.floor);
  const [w, h] = sliceSize();
  if (Math.max(u0, u1) < 0 || Math.min(u0, u1) >= w || Math.max(v0, v1) < 0 || Math.min(v0, v1) >= h) return;
  const lo = [0, 0, 0];
  const hi = dims().map((n) => n - 1);
  const clamp = (x, n) => Math.max(0, Math.min(n - 1, x));
  lo[a] = clamp(Math.min(u0, u1), w); hi[a] = clamp(Math.max(u0, u1), w);
  lo[b] = clamp(Math.min(v0, v1), h); hi[b] = clamp(Math.max(v0, v1), h);
  selected(lo, hi);
}

let probeAt = '';
let probeBusy = false;
async function probe(px, py) {
  const [u, v] = toVoxel(px, py).map(Math.floor);
  const [w, h] = sliceSize();
  if (u < 0 || v < 0 || u >= w || v >= h) { $('readout').textContent = 'voxel: -'; probeAt = ''; return; }
  const idx = [0, 0, 0];
  const [a, b] = PLANE[S.axis];
  idx[a] = u; idx[b] = v; idx[axisIndex()] = S.index[S.axis];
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

export function wire() {
  const canvas = $('slice');
  new ResizeObserver(resize).observe($('canvas-wrap'));
  resize();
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
    if (e.button === 2 || e.button === 1 || e.shiftKey) drag = { kind: 'pan', last: p };
    else if (e.button === 0) drag = { kind: 'select', start: p, at: p, moved: false };
    e.preventDefault();
  });
  window.addEventListener('mousemove', (e) => {
    const r = canvas.getBoundingClientRect();
    const p = [e.clientX - r.left, e.clientY - r.top];
    if (drag?.kind === 'pan') {
      const v = view();
      S.zoom[S.axis] = { zoom: v.zoom, pan: [v.pan[0] + p[0] - drag.last[0], v.pan[1] + p[1] - drag.last[1]], fitted: false };
      drag.last = p;
      draw();
    } else if (drag?.kind === 'select') {
      drag.at = p;
      drag.moved ||= Math.hypot(p[0] - drag.start[0], p[1] - drag.start[1]) > 3;
      draw();
    }
    if (e.target === canvas && S.info) probe(...p);
  });
  window.addEventListener('mouseup', () => {
    const d = drag;
    drag = null;
    if (d?.kind === 'pan') changed();
    if (d?.kind === 'select' && d.moved) selectRectangle(d.start, d.at);
    else draw();
  });
}
