// Live updates: the session's event stream (server-sent events), the status line under the
// facts (stream mode, the running stage, planner progress) and the event log.

import { watchEvents } from './api.js';
import { fill, h, num } from './dom.js';
import { loadIterations } from './iterations.js';
import { stageName } from './stages.js';

/** How often the session is read while its event stream is down. */
export const POLL_MS = 2000;

/** Follows the session's event stream; while it is down, the view polls the session. */
export function watch(view) {
  view.watcher = watchEvents(`${view.base}/events`, {
    onEvent: (kind, data, id) => onEvent(view, kind, data, id),
    onMode: (mode) => {
      if (view.closed && mode !== 'closed') return;
      view.mode = mode;
      if (mode === 'down' && view.session?.status === 'finished') {
        // The stream ended with the session: every event was sent, no more will come.
        view.watcher?.close();
        return;
      }
      // While the stream is down, poll the session so that no change is missed.
      view.setPoll(mode === 'down' ? POLL_MS : view.afterEnd());
      renderLive(view);
    },
  });
}

/** One event: logged, then shown (progress), or the iterations or the session read again. */
function onEvent(view, kind, data, id) {
  view.events.push({ id, kind, data });
  if (view.events.length > 300) view.events.shift();
  renderEvents(view);
  if (kind === 'planner_progress') {
    view.progress = { ...data, at: new Date().toISOString() };
    renderLive(view);
  } else if (kind === 'report_ready') {
    // A new iteration's report is shown; a replayed one (the stream starts with the log)
    // leaves the selection where it is.
    const newest = Math.max(0, ...(view.iterations ?? []).map((i) => i.number));
    if (view.selected === null || (data.iteration ?? 0) >= newest) view.selected = data.iteration ?? view.selected;
    loadIterations(view);
  } else {
    scheduleRefresh(view);
  }
}

/** Reads the session again soon (events in quick succession are one read). */
function scheduleRefresh(view) {
  if (view.pending) return;
  view.pending = setTimeout(() => {
    view.pending = null;
    view.refresh();
  }, 60);
}

/** The event log (newest first), with its count. */
export function renderEvents(view) {
  fill(view.el.eventCount, `(${view.events.length})`);
  const describe = ({ kind, data }) => {
    if (kind === 'stage') return `stage ${data.stage} (${data.status}), revision ${data.revision}, iteration ${data.iteration}`;
    if (kind === 'report_ready') return `report of iteration ${data.iteration}: ${data.consistent ? 'consistent' : 'inconsistent'}`;
    if (kind === 'planner_progress') return `planner: ${data.expanded} expanded, ${data.generated} generated`;
    return `${kind}: ${JSON.stringify(data)}`;
  };
  fill(
    view.el.events,
    view.events
      .slice()
      .reverse()
      .map((e) => h('li', null, h('code', null, `#${e.id}`), ' ', describe(e))),
  );
}

/** The status line: how updates arrive, and what is running. */
export function renderLive(view) {
  const modes = {
    connecting: 'connecting to the event stream…',
    live: 'live (server-sent events)',
    down: `the event stream is down, reconnecting; polling every ${POLL_MS / 1000} s meanwhile`,
    closed: 'stream closed (the session is finished)',
  };
  const p = view.progress;
  fill(
    view.el.live,
    'Updates: ',
    modes[view.mode] ?? view.mode,
    view.session?.status === 'running' && [
      ' — ',
      h('span', { class: 'running' }, `${stageName(view.session.stage)} is running`),
      p &&
        ` — planner: ${p.expanded ?? '?'} states expanded, ${p.generated ?? '?'} generated` +
          (p.best !== undefined && p.best !== null ? `, best ${typeof p.best === 'number' ? num(p.best, 3) : JSON.stringify(p.best)}` : '') +
          ` (at ${p.at})`,
    ],
  );
}
