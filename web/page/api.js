// The page's side of the JSON API (web/server.h): every request carries the
// token, every answer's X-Holefill-Version goes to the version listener,
// and failures become messages in the user's words. A server that does not
// answer, or no longer knows this page's token, is shown in the banner: the
// page cannot work until it is reopened.
const token = new URLSearchParams(location.search).get('token') || '';
let onVersion = () => {};

// fn(version) is called with the version of every answer.
export function listenToVersions(fn) { onVersion = fn; }

export function banner(text) {
  const el = document.getElementById('banner');
  el.textContent = text;
  el.hidden = !text;
}

// An answer the server refused; `body` is its JSON ({error, cancelled,
// conflict, exists}) when it sent JSON.
export class ApiError extends Error {
  constructor(message, status, body = {}) {
    super(message);
    this.status = status;
    this.body = body;
  }
}

export const STOPPED = "the viewer's server does not answer: it was stopped (Ctrl-C in its terminal) or it " +
  'crashed. Start holefill view again and open the address it prints.';
export const STALE_TOKEN = "this page's token is not valid here any more: the viewer was restarted. Open the " +
  'address it printed when it started (it ends in ?token=...).';

export async function api(path, { method = 'GET', body, as = 'json' } = {}) {
  let res;
  try {
    res = await fetch(path, {
      method,
      headers: { 'X-Holefill-Token': token, ...(body ? { 'Content-Type': 'application/json' } : {}) },
      body: body ? JSON.stringify(body) : undefined,
    });
  } catch {
    banner(STOPPED);
    throw new ApiError(STOPPED, 0);
  }
  const version = res.headers.get('X-Holefill-Version');
  if (version !== null) onVersion(Number(version));
  if (!res.ok) {
    let json = {};
    try { json = await res.json(); } catch { /* not JSON */ }
    if (res.status === 403 && /token/.test(json.error || '')) {
      banner(STALE_TOKEN);
      throw new ApiError(STALE_TOKEN, 403, json);
    }
    throw new ApiError(json.error || `HTTP ${res.status}`, res.status, json);
  }
  banner('');
  return as === 'json' ? res.json() : as === 'blob' ? res.blob() : as === 'text' ? res.text() : res.arrayBuffer();
}
