// The hpom operator console: the API key, libraries, jobs, and which session is open.
// The session view itself is in session.js.

import { api, apiKey, apiWithStatus } from './api.js';
import { fileInto, fill, h, showProblem, time } from './dom.js';
import { openSession } from './session.js';

const $ = (id) => document.getElementById(id);
const PAGE = 20;

// --- API key -------------------------------------------------------------------------------

function showKeyState() {
  fill($('key-state'), apiKey.get() ? 'a key is set for this tab' : 'no key');
}

$('key-form').addEventListener('submit', (e) => {
  e.preventDefault();
  const k = $('api-key').value.trim();
  if (k) apiKey.set(k);
  else apiKey.clear();
  $('api-key').value = '';
  showKeyState();
  refreshAll();
});

$('key-forget').addEventListener('click', () => {
  apiKey.clear();
  showKeyState();
  refreshAll();
});

// --- Paged lists ---------------------------------------------------------------------------

/**
 * A list of `path` with the API's cursor pages: `render(items)` fills the table; the pager
 * offers the newest page and the next older one.
 */
function pagedList(path, pager, errorBox, render, cursor = 'before', query = () => ({})) {
  const state = { cursors: [null] };
  async function load() {
    const before = state.cursors[state.cursors.length - 1];
    const q = new URLSearchParams({ limit: String(PAGE), ...query() });
    if (before) q.set(cursor, before);
    try {
      const page = await api('GET', `${path}?${q}`);
      showProblem(errorBox, null);
      await render(page.items);
      const n = state.cursors.length;
      fill(
        pager,
        h('button', { type: 'button', disabled: n === 1, onclick: () => { state.cursors = [null]; load(); } }, 'Newest'),
        h('span', null, ` page ${n} `),
        h(
          'button',
          { type: 'button', disabled: !page.next, onclick: () => { state.cursors.push(page.next); load(); } },
          'Older',
        ),
      );
      return page.items;
    } catch (err) {
      showProblem(errorBox, err);
      return [];
    }
  }
  return { load, reset: () => { state.cursors = [null]; return load(); } };
}

// --- Libraries -----------------------------------------------------------------------------

/** Library versions by id, as far as they have been seen (job rows name theirs). */
const libraries = new Map();

async function libraryOf(id) {
  if (!libraries.has(id)) {
    try {
      const lib = await api('GET', `/api/v1/libraries/${id}`);
      libraries.set(id, { id, name: lib.name, version: lib.version });
    } catch {
      return null;
    }
  }
  return libraries.get(id);
}

const libraryList = pagedList('/api/v1/libraries', $('library-pager'), $('library-list-error'), (items) => {
  for (const l of items) libraries.set(l.id, l);
  fill(
    $('library-table').tBodies[0],
    items.length === 0 && h('tr', null, h('td', { colspan: 4 }, 'No libraries yet.')),
    items.map((l) =>
      h('tr', null, h('td', null, l.name), h('td', null, l.version), h('td', null, time(l.created_at)), h('td', null, h('code', null, l.id))),
    ),
  );
  fillLibrarySelect(items);
});

/** The job form's choice of library versions (name + version, as jobs refer to them). */
function fillLibrarySelect(items) {
  const sel = $('job-library');
  const keep = sel.value;
  fill(
    sel,
    items.length === 0 && h('option', { value: '' }, 'no library stored yet'),
    items.map((l) => {
      const value = JSON.stringify({ name: l.name, version: l.version });
      return h('option', { value, selected: value === keep }, `${l.name} ${l.version}`);
    }),
  );
}

fileInto($('library-file'), $('library-json'));

$('library-form').addEventListener('submit', async (e) => {
  e.preventDefault();
  const version = $('library-version').value.trim();
  fill($('library-result'));
  showProblem($('library-errors'), null);
  try {
    const r = await apiWithStatus(
      'POST',
      `/api/v1/libraries?version=${encodeURIComponent(version)}`,
      $('library-json').value,
    );
    const l = r.body;
    fill(
      $('library-result'),
      r.status === 201 ? 'Stored ' : 'Already stored (the same document): ',
      h('strong', null, `${l.name} ${l.version}`),
      ` as ${l.id}.`,
    );
    await libraryList.reset();
    $('job-library').value = JSON.stringify({ name: l.name, version: l.version });
  } catch (err) {
    showProblem($('library-errors'), err);
  }
});

// --- Jobs ----------------------------------------------------------------------------------

const jobList = pagedList('/api/v1/jobs', $('job-pager'), $('job-list-error'), async (items) => {
  const rows = [];
  for (const j of items) {
    const lib = await libraryOf(j.library_id);
    rows.push(
      h(
        'tr',
        null,
        h('td', null, time(j.created_at)),
        h('td', null, j.name ?? '—'),
        h('td', null, lib ? `${lib.name} ${lib.version}` : h('code', null, j.library_id)),
        h('td', null, h('code', null, j.id)),
        h(
          'td',
          null,
          h('button', { type: 'button', onclick: (e) => startSession(j, e.currentTarget) }, 'Start session'),
          ' ',
          h('button', { type: 'button', onclick: () => showJobSessions(j) }, 'Sessions'),
        ),
      ),
    );
  }
  fill($('job-table').tBodies[0], rows.length ? rows : h('tr', null, h('td', { colspan: 5 }, 'No jobs yet.')));
});

fileInto($('job-file'), $('job-scenario'));

$('job-form').addEventListener('submit', async (e) => {
  e.preventDefault();
  fill($('job-result'));
  const errors = $('job-errors');
  showProblem(errors, null);
  if (!$('job-library').value) {
    showProblem(errors, { code: 'no_library', message: 'store a library version first' });
    return;
  }
  let scenario;
  try {
    scenario = JSON.parse($('job-scenario').value);
  } catch (err) {
    showProblem(errors, { code: 'malformed_json', message: `the scenario is not JSON (checked in the browser): ${err.message}` });
    return;
  }
  const limit = $('job-iterations').value.trim();
  if (limit && scenario && typeof scenario === 'object') {
    scenario.settings = { ...(scenario.settings ?? {}), max_iterations: Number(limit) };
  }
  const body = {
    library: JSON.parse($('job-library').value),
    name: $('job-name').value.trim() || null,
    scenario,
    limits: { timeout_seconds: Number($('job-timeout').value), first_only: $('job-first').checked },
  };
  try {
    const job = await api('POST', '/api/v1/jobs', body);
    fill($('job-result'), 'Created job ', h('code', null, job.id), job.name ? ` (${job.name})` : '', '.');
    await jobList.reset();
  } catch (err) {
    showProblem(errors, err);
  }
});

// --- Sessions ------------------------------------------------------------------------------

/** What a listed session waits for, in words: the operator's actions, or a worker. */
function waitsFor(s) {
  if (!s.waiting_for) return s.status === 'finished' ? 'nothing (finished)' : s.status;
  return s.waiting_for.kind === 'operator'
    ? `an operator: ${s.waiting_for.actions.join(', ')}`
    : 'a worker (a stage is running)';
}

const sessionList = pagedList(
  '/api/v1/sessions',
  $('sessions-pager'),
  $('sessions-list-error'),
  (items) =>
    fill(
      $('sessions-table').tBodies[0],
      items.length === 0 && h('tr', null, h('td', { colspan: '5' }, 'None.')),
      items.map((s) =>
        h(
          'tr',
          { 'data-session': s.id },
          h('td', null, sessionLink(s.id)),
          h('td', null, s.stage),
          h('td', null, waitsFor(s)),
          h('td', null, h('code', null, s.job_id.slice(0, 8))),
          h('td', null, time(s.updated_at)),
        ),
      ),
    ),
  'after',
  () => {
    const v = $('sessions-waiting').value;
    if (v === 'finished') return { status: 'finished' };
    return v ? { waiting_for: v } : {};
  },
);

$('sessions-waiting').addEventListener('change', () => sessionList.reset());

const RECENT = 'hpom.recentSessions';

function recent() {
  try {
    return JSON.parse(localStorage.getItem(RECENT) ?? '[]');
  } catch {
    return [];
  }
}

function remember(s, job) {
  const list = [{ id: s.id, job: job.name ?? job.id, created_at: s.created_at }, ...recent().filter((r) => r.id !== s.id)];
  localStorage.setItem(RECENT, JSON.stringify(list.slice(0, 20)));
  showRecent();
}

function showRecent() {
  const list = recent();
  fill(
    $('recent-sessions'),
    list.length === 0 && h('li', null, 'None yet.'),
    list.map((r) =>
      h('li', null, sessionLink(r.id), ` — job ${r.job}, started `, time(r.created_at)),
    ),
  );
}

/** The job's sessions as the server lists them (newest first, the first page). */
async function showJobSessions(job) {
  $('job-sessions-h').hidden = false;
  $('job-sessions-h').textContent = `Sessions of job ${job.name ?? job.id}`;
  try {
    const page = await api('GET', `/api/v1/jobs/${job.id}/sessions?limit=50`);
    fill(
      $('job-sessions'),
      page.items.length === 0 && h('li', null, 'None yet.'),
      page.items.map((s) =>
        h('li', null, sessionLink(s.id), ` — ${s.stage} (${s.status}), started `, time(s.created_at)),
      ),
    );
  } catch (err) {
    showProblem($('job-list-error'), err);
  }
}

async function startSession(job, button) {
  button.disabled = true;
  try {
    const s = await api('POST', `/api/v1/jobs/${job.id}/sessions`, {});
    remember(s, job);
    navigate(s.id);
  } catch (err) {
    showProblem($('job-list-error'), err);
  } finally {
    button.disabled = false;
  }
}

$('open-session-form').addEventListener('submit', (e) => {
  e.preventDefault();
  const id = $('open-session-id').value.trim();
  if (!id) return;
  navigate(id, true);
});

// Deep links: a session's URL is /sessions/{id} (the server serves this page there too);
// the older /#session={id} links still open it, and are rewritten to the new form.

/** The id of the session shown, or null. */
let shown = null;

/** A link to a session's own URL that opens it in place (a new tab with the usual keys). */
function sessionLink(id) {
  return h(
    'a',
    {
      href: `/sessions/${encodeURIComponent(id)}`,
      onclick: (e) => {
        if (e.button !== 0 || e.metaKey || e.ctrlKey || e.shiftKey || e.altKey) return;
        e.preventDefault();
        navigate(id);
      },
    },
    `Session ${id}`,
  );
}

/** Shows session `id` at its URL (`force`: open it again even if it is the one shown). */
function navigate(id, force = false) {
  const url = `/sessions/${encodeURIComponent(id)}`;
  if (location.pathname !== url || location.hash) history.pushState(null, '', url);
  if (force) shown = null;
  route();
}

/** The session named by the URL: `/sessions/{id}` or `#session={id}`. */
function sessionInUrl() {
  const old = /^#session=([\w-]+)$/.exec(location.hash);
  if (old) {
    history.replaceState(null, '', `/sessions/${old[1]}`);
    return old[1];
  }
  const m = /^\/sessions\/([\w-]+)\/?$/.exec(location.pathname);
  return m ? decodeURIComponent(m[1]) : null;
}

function route() {
  const id = sessionInUrl();
  // A session's own URL shows the session first; the lists follow.
  $('main').classList.toggle('session-first', Boolean(id));
  if (id && id !== shown) {
    shown = id;
    document.title = `Session ${id} — hpom operator console`;
    openSession($('session-view'), id);
    $('session').scrollIntoView();
  }
}

window.addEventListener('hashchange', route);
window.addEventListener('popstate', route);

/** Loads the lists again, and the open session (after the key changed). */
function refreshAll() {
  libraryList.reset().then(() => jobList.reset());
  sessionList.reset();
  shown = null;
  route();
}

showKeyState();
showRecent();
refreshAll();
