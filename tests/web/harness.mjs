// What the viewer's browser tests share: the holefill binary, a `holefill
// view` process and its printed URL, Debian's chromium through
// playwright-core (web/node_modules; no browser download), checks that are
// printed and counted, and polling in the page.
import { spawn, execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const require = createRequire(new URL('../../web/package.json', import.meta.url));
const { chromium } = require('playwright-core');

export const binary = path.resolve(process.argv[2] || 'build/holefill');
export const shots = process.argv[3] ? path.resolve(process.argv[3]) : null;
export const work = fs.mkdtempSync(path.join(os.tmpdir(), 'holefill-viewer-'));

let failures = 0;
export function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
  return ok;
}

export function holefill(...args) {
  return execFileSync(binary, args, { cwd: work, encoding: 'utf8' });
}

export function counts(file) {
  const info = holefill('info', file);
  const n = (name) => Number(info.match(new RegExp(`^\\s*${name}\\s+(\\d+)`, 'm'))[1]);
  return { empty: n('EMPTY'), unseen: n('UNSEEN'), seen: n('SEEN') };
}

export function pageCounts(page) {
  return page.evaluate(() => ['empty', 'unseen', 'seen'].map(
    (k) => Number(document.getElementById(`count-${k}`).textContent.replaceAll(',', ''))));
}

// Polls fn(arg) in the page until it is true. (Playwright's waitForFunction
// compiles its predicate in the page, which the page's strict CSP forbids;
// the tests keep the CSP, so that the page is checked as users get it.)
export async function waitFor(page, fn, arg = undefined, { timeout = 30000 } = {}) {
  const end = Date.now() + timeout;
  while (!(await page.evaluate(fn, arg))) {
    if (Date.now() > end) throw new Error(`timed out waiting for ${fn}`);
    await new Promise((r) => setTimeout(r, 25));
  }
}

// Until the page's work queue is empty (body.busy is set while a task runs).
export function idle(page) {
  return waitFor(page, () => !document.body.classList.contains('busy'));
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const servers = [];
// Starts `holefill view ARGS...` in the work folder; resolves once it has
// printed its URL. The process is killed if the test fails.
export async function startServer(args) {
  const proc = spawn(binary, ['view', ...args], { cwd: work });
  servers.push(proc);
  const s = { proc, out: '', err: '' };
  proc.stdout.on('data', (d) => { s.out += d; });
  proc.stderr.on('data', (d) => { s.err += d; });
  s.exited = new Promise((resolve) => proc.on('exit', (code, signal) => resolve({ code, signal })));
  s.url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no URL printed: ${s.out} ${s.err}`)), 60000);
    proc.stdout.on('data', () => {
      const m = s.out.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/);
      if (m) { clearTimeout(timer); resolve(m[0]); }
    });
  });
  s.port = Number(new URL(s.url).port);
  s.token = new URL(s.url).searchParams.get('token');
  return s;
}

export function launch() {
  return chromium.launch({
    executablePath: process.env.HOLEFILL_CHROMIUM || '/usr/bin/chromium', headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
}

// Runs main(); exits 0 when every check passed, 1 otherwise or after
// `seconds`.
export function run(main, seconds) {
  const fail = (message) => {
    console.log(`FAIL ${message}`);
    for (const p of servers) if (p.exitCode === null) p.kill('SIGKILL');
    process.exit(1);
  };
  const timeout = setTimeout(() => fail('timed out'), seconds * 1000);
  main().then(() => {
    clearTimeout(timeout);
    for (const p of servers) if (p.exitCode === null) p.kill('SIGKILL');
    fs.rmSync(work, { recursive: true, force: true });
    console.log(failures ? `${failures} check(s) failed` : 'all checks passed');
    process.exit(failures ? 1 : 0);
  }, (e) => fail(e.stack || e));
}
