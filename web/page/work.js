// The page's work queue: every click that asks the server for work is a
// task, run one at a time in the order clicked; while one runs the others
// wait, and the header shows what runs, what waits, and the progress of long
// work. Nothing is dropped silently: a task asked for while an identical
// one (same key) runs or waits is refused with a message, and cancel stops
// the running task (cooperatively, on the server) and drops the waiting
// ones, saying how many.
import { api } from './api.js';

const $ = (id) => document.getElementById(id);
const Q = { running: null, waiting: [], dropped: 0 };
let say = () => {};

// fn(text, isError) shows a message (the page's status line).
export function sayWith(fn) { say = fn; }

// Every task, for the browser tests: label and outcome, in order run.
export const ran = [];

function show() {
  $('work').classList.toggle('idle', !Q.running);
  document.body.classList.toggle('busy', !!Q.running);
  if (!Q.running) { $('work-text').textContent = 'idle'; return; }
  const waiting = Q.waiting.map((t) => t.label);
  $('work-text').textContent = `running: ${Q.running.label}` +
    (waiting.length ? ` · waiting (${waiting.length}): ${waiting.join(', ')}` : '');
  $('work-progress').classList.toggle('unused', !Q.running.job);
  $('cancel').classList.toggle('unused', !Q.running.job && waiting.length === 0);
}

// A name for one piece of long work (the server's "job").
function jobName() {
  return `j${Date.now().toString(36)}${Math.floor(Math.random() * 1e9).toString(36)}`;
}

// Queues fn(task); task.job is a job name when `long` (pass it to the
// server; progress is then polled and shown). Returns false if refused.
export function enqueue(label, fn, { key = null, long = false } = {}) {
  const same = (t) => t && key !== null && t.key === key;
  if (same(Q.running) || Q.waiting.some(same)) {
    say(`${label}: already ${same(Q.running) ? 'running' : 'waiting'}; not asked twice`, true);
    return false;
  }
  Q.waiting.push({ label, fn, key, job: long ? jobName() : null });
  show();
  if (!Q.running) pump();
  return true;
}

export function isBusy() { return !!Q.running; }

async function pump() {
  while (Q.waiting.length) {
    const task = Q.waiting.shift();
    Q.running = task;
    show();
    const poll = task.job ? setInterval(() => progress(task), 200) : null;
    try {
      await task.fn(task);
      ran.push({ label: task.label, ok: true });
    } catch (e) {
      ran.push({ label: task.label, ok: false, error: e.message });
      if (e.body?.cancelled) say(`${task.label}: cancelled; nothing was changed`, true);
      else say(`${task.label}: ${e.message}`, true);
    } finally {
      if (poll) clearInterval(poll);
      $('work-progress').value = 0;
      Q.running = null;
    }
  }
  show();
}

async function progress(task) {
  if (Q.running !== task) return;
  try {
    const p = await api('/api/progress');
    const job = p.jobs.find((j) => j.job === task.job);
    if (!job || Q.running !== task) return;
    $('work-progress').value = job.fraction;
    $('work-text').textContent = `running: ${task.label} · ${job.stage || 'starting'} ` +
      `${Math.round(job.fraction * 100)}%${job.cancelling ? ' · cancelling...' : ''}` +
      (Q.waiting.length ? ` · waiting (${Q.waiting.length}): ${Q.waiting.map((t) => t.label).join(', ')}` : '');
  } catch { /* the task's own request reports the failure */ }
}

export async function cancel() {
  const dropped = Q.waiting.length;
  Q.waiting.length = 0;
  const task = Q.running;
  if (task?.job) await api('/api/cancel', { method: 'POST', body: { job: task.job } }).catch(() => {});
  say(`cancel: ${task?.job ? `stopping ${task.label}` : 'nothing long is running'}` +
      (dropped ? `; dropped ${dropped} waiting click(s)` : ''));
  show();
}
