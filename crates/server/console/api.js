// The console's one way to the API: JSON requests with the bearer key, errors in the API's
// shape ({code, message, details}), downloads, and a session's server-sent events.

const KEY = 'hpom.apiKey';

/** The bearer key, kept for this tab only (sessionStorage). */
export const apiKey = {
  get: () => sessionStorage.getItem(KEY) ?? '',
  set: (k) => sessionStorage.setItem(KEY, k),
  clear: () => sessionStorage.removeItem(KEY),
};

/** An error answer of the API (or a failure to reach it, code `network_error`). */
export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.message);
    this.status = status;
    this.code = problem.code;
    this.details = problem.details ?? null;
  }
}

function headers(extra = {}) {
  const h = { ...extra };
  const k = apiKey.get();
  if (k) h.Authorization = `Bearer ${k}`;
  return h;
}

async function send(method, path, body) {
  const init = { method, headers: headers() };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    // A string is sent as it is (a pasted document keeps its bytes); anything else as JSON.
    init.body = typeof body === 'string' ? body : JSON.stringify(body);
  }
  let res;
  try {
    res = await fetch(path, init);
  } catch (e) {
    throw new ApiError(0, { code: 'network_error', message: `no answer from the server: ${e.message}` });
  }
  if (!res.ok) {
    const text = await res.text();
    let problem;
    try {
      problem = JSON.parse(text);
    } catch {
      problem = null;
    }
    if (!problem || typeof problem.code !== 'string') {
      problem = { code: `http_${res.status}`, message: text.slice(0, 300) || res.statusText };
    }
    throw new ApiError(res.status, problem);
  }
  return res;
}

/** A JSON request; resolves to the parsed body (null for an empty one). */
export async function api(method, path, body) {
  const res = await send(method, path, body);
  const text = await res.text();
  return text ? JSON.parse(text) : null;
}

/** The same, with the status too (`200` and `201` mean different things for libraries). */
export async function apiWithStatus(method, path, body) {
  const res = await send(method, path, body);
  const text = await res.text();
  return { status: res.status, body: text ? JSON.parse(text) : null };
}

/** A GET of a text resource (PDDL, CSV). */
export async function getText(path) {
  const res = await send('GET', path);
  return res.text();
}

/** Fetches `path` with the key and saves it as `filename`. */
export async function download(path, filename) {
  const res = await send('GET', path);
  const url = URL.createObjectURL(await res.blob());
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10_000);
}

const KINDS = ['stage', 'planner_progress', 'report_ready', 'signed_off', 'reconciled'];
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/**
 * Follows the server-sent events at `path`. `onEvent(kind, data, id)` gets every event;
 * `onMode(mode)` hears the stream's state: `live`, `down` (not connected; it retries, and the
 * caller should poll meanwhile) or `closed`. EventSource cannot send an Authorization header,
 * so with a key the same stream is read with fetch, resuming with Last-Event-ID.
 */
export function watchEvents(path, { onEvent, onMode }) {
  let closed = false;
  let last = 0;
  let source = null;
  let abort = null;

  const deliver = (kind, raw, id) => {
    if (id) last = Number(id);
    let data = null;
    try {
      data = JSON.parse(raw);
    } catch {
      data = raw;
    }
    onEvent(kind, data, last);
  };

  function viaEventSource() {
    if (closed) return;
    source = new EventSource(path);
    source.onopen = () => onMode('live');
    for (const kind of KINDS) {
      source.addEventListener(kind, (e) => deliver(kind, e.data, e.lastEventId));
    }
    source.onerror = () => {
      if (closed) return;
      onMode('down');
      // EventSource retries by itself, except after an error status: then try again later.
      if (source.readyState === EventSource.CLOSED) setTimeout(viaEventSource, 5000);
    };
  }

  async function viaFetch() {
    let delay = 1000;
    while (!closed) {
      try {
        abort = new AbortController();
        const h = headers({ Accept: 'text/event-stream' });
        if (last) h['Last-Event-ID'] = String(last);
        const res = await fetch(path, { headers: h, signal: abort.signal, cache: 'no-store' });
        if (!res.ok || !res.body) throw new Error(`HTTP ${res.status}`);
        delay = 1000;
        onMode('live');
        const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
        let buf = '';
        for (;;) {
          const { value, done } = await reader.read();
          if (done) break;
          buf += value.replace(/\r\n?/g, '\n');
          let end;
          while ((end = buf.indexOf('\n\n')) >= 0) {
            const block = buf.slice(0, end);
            buf = buf.slice(end + 2);
            let kind = 'message';
            let id = '';
            const data = [];
            for (const line of block.split('\n')) {
              if (line.startsWith(':')) continue;
              const i = line.indexOf(':');
              const field = i < 0 ? line : line.slice(0, i);
              const val = i < 0 ? '' : line.slice(i + 1).replace(/^ /, '');
              if (field === 'event') kind = val;
              else if (field === 'id') id = val;
              else if (field === 'data') data.push(val);
            }
            if (data.length) deliver(kind, data.join('\n'), id);
          }
        }
      } catch {
        if (closed) return;
        delay = Math.min(delay * 2, 10_000);
      }
      if (closed) return;
      // The stream ended or failed (the session finished, the server restarts, a proxy cut
      // it): resume after the last event.
      onMode('down');
      await sleep(delay);
    }
  }

  if (!apiKey.get() && 'EventSource' in window) viaEventSource();
  else viaFetch();

  return {
    close() {
      closed = true;
      source?.close();
      abort?.abort();
      onMode('closed');
    },
  };
}
