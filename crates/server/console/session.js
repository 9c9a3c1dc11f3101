// The session view: the HITL state machine of one job (SPEC §4) as the operator sees it.
// This module lays the view out and keeps it current (reads, polling, the revision on
// screen); each part is drawn by its own module: stepper.js (stages and facts), events.js
// (event stream, status line, event log), actions.js (the operator's panel), iterations.js
// (iterations, their plans, report and diff), commands.js and signoff.js (after
// acceptance). Stage names come from the API (stages.js).

import { api } from './api.js';
import { fill, h, showProblem } from './dom.js';
import { act, renderPanel } from './actions.js';
import { loadCommands } from './commands.js';
import { POLL_MS, renderLive, watch } from './events.js';
import { loadIterations } from './iterations.js';
import { reconciliationBox } from './signoff.js';
import { loadStages } from './stages.js';
import { renderFacts, renderStepper } from './stepper.js';

/** How often an accepted session is read again (its event stream has ended, but sign-offs
 * and telemetry from other clients still come). */
const ACCEPTED_POLL_MS = 3000;

let open = null;

/** Shows session `id` in `root` (closing the one shown before). */
export function openSession(root, id) {
  open?.close();
  open = new SessionView(root, id);
  open.start();
}

class SessionView {
  constructor(root, id) {
    this.id = id;
    this.base = `/api/v1/sessions/${id}`;
    this.session = null;
    this.job = null;
    this.library = null;
    this.iterations = [];
    this.selected = null;
    this.events = [];
    this.progress = null;
    this.mode = 'connecting';
    this.el = {
      facts: h('dl', { class: 'facts' }),
      stepper: h('ol', { class: 'stepper', 'aria-label': 'Stages' }),
      live: h('p', { class: 'live', role: 'status' }),
      error: h('div', { class: 'action-error', 'aria-live': 'assertive' }),
      note: h('p', { class: 'note', role: 'status' }),
      panel: h('fieldset', { class: 'panel', tabindex: '-1' }),
      iterList: h('div', { class: 'iter-list' }),
      iterDetail: h('div', { class: 'iter-detail' }),
      commands: h('div', { class: 'commands' }),
      telemetry: h('div', { class: 'telemetry' }),
      events: h('ol', { class: 'events' }),
      eventCount: h('span'),
    };
    const e = this.el;
    fill(
      root,
      h('p', { class: 'session-id' }, 'Session ', h('code', null, id)),
      e.stepper,
      e.facts,
      e.live,
      e.error,
      e.note,
      e.panel,
      h('section', { 'aria-labelledby': 'iterations-h' }, h('h3', { id: 'iterations-h' }, 'Iterations'), e.iterList, e.iterDetail),
      h(
        'section',
        { 'aria-labelledby': 'commands-h' },
        h('h3', { id: 'commands-h' }, 'Accepted command sequence'),
        e.commands,
        e.telemetry,
      ),
      h('details', { class: 'event-log' }, h('summary', null, 'Event log ', e.eventCount), e.events),
    );
    fill(e.commands, h('p', { class: 'hint' }, 'Shown once the session is accepted.'));
  }

  async start() {
    try {
      // Without the stages' names the view still works (it shows their ids).
      const [session, stagesError] = await Promise.all([api('GET', this.base), loadStages().then(() => null, (err) => err)]);
      this.setSession(session);
      if (stagesError) showProblem(this.el.error, stagesError);
    } catch (err) {
      showProblem(this.el.error, err);
      return;
    }
    try {
      this.job = await api('GET', `/api/v1/jobs/${this.session.job_id}`);
      const lib = await api('GET', `/api/v1/libraries/${this.job.library.id}`);
      this.library = lib.body;
      this.render();
      loadIterations(this);
    } catch (err) {
      showProblem(this.el.error, err);
    }
    // Also for a finished session: the stream replays its event log, then ends.
    watch(this);
  }

  close() {
    this.closed = true;
    this.watcher?.close();
    clearInterval(this.poller);
    clearTimeout(this.pending);
  }

  // --- Reading the session ------------------------------------------------------------------

  /** Reads the session again. */
  async refresh() {
    if (this.closed) return;
    try {
      this.setSession(await api('GET', this.base));
    } catch (err) {
      showProblem(this.el.error, err);
    }
  }

  /** Shows session `s` (unless it is older than the one shown) and what it moved. */
  setSession(s) {
    if (this.closed) return;
    const prev = this.session;
    // Revisions only grow; a reply that left the server before the one shown (a GET from an
    // event, overtaken by an action's answer) would take the view, and the next action's
    // revision, back in time.
    if (prev && prev.id === s.id && s.revision < prev.revision) return;
    this.session = s;
    if (s.status !== 'running') this.progress = null;
    this.render();
    if (prev && (prev.iteration !== s.iteration || prev.stage !== s.stage)) loadIterations(this);
    // Accepted is not the end: a sign-off or a telemetry report moves the revision, and a
    // round planned from telemetry leaves `accepted` and may come back with other commands.
    if (s.stage === 'accepted') {
      if (this.commandsRevision !== s.revision) loadCommands(this);
    } else if (this.commandsRevision !== undefined) {
      this.commandsRevision = undefined;
      fill(this.el.commands, h('p', { class: 'hint' }, 'Shown once the session is accepted again.'));
    }
    if (s.status === 'finished' && this.mode === 'down') this.watcher?.close();
    if (this.mode === 'closed') this.setPoll(this.afterEnd());
  }

  /**
   * How often to read the session once its event stream has ended: an accepted session still
   * takes sign-offs and telemetry (from other clients too), and a round planned from telemetry
   * runs without the stream, so it is read as while the stream is down; otherwise never.
   */
  afterEnd() {
    if (this.closed || this.mode !== 'closed') return null;
    const s = this.session;
    if (s?.status === 'running' || s?.status === 'waiting_operator') return POLL_MS;
    return s?.stage === 'accepted' ? ACCEPTED_POLL_MS : null;
  }

  /** Reads the session every `ms` (null: stops). */
  setPoll(ms) {
    if (this.pollEvery === ms) return;
    clearInterval(this.poller);
    this.poller = ms ? setInterval(() => this.refresh(), ms) : null;
    this.pollEvery = ms;
  }

  // --- What the panels call back (compare.js) -----------------------------------------------

  /** Sends `event` with the revision on screen (see actions.js). */
  act(event, what) {
    return act(this, event, what);
  }

  /** Draws the operator's panel again (see actions.js). */
  renderPanel(s) {
    renderPanel(this, s);
  }

  // --- Rendering ---------------------------------------------------------------------------

  render() {
    const s = this.session;
    if (!s) return;
    renderStepper(this, s);
    renderFacts(this, s);
    renderLive(this);
    // Drawn again only when another report came (polling must not replace what is read).
    const reports = s.state?.reconciliations?.length ?? 0;
    if (reports !== this.telemetryShown) {
      this.telemetryShown = reports;
      fill(this.el.telemetry, reconciliationBox(this));
    }
    // The panel holds the operator's unsent edits: draw it again only when the session moved.
    const key = `${s.revision}/${s.status}/${this.library ? 'lib' : ''}`;
    if (key !== this.panelKey) {
      this.panelKey = key;
      renderPanel(this, s);
    }
  }
}
