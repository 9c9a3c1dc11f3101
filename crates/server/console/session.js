// The session view: the HITL state machine of one job (SPEC §4) as the operator sees it —
// stage stepper, facts, the actions the stage allows, live events, iterations with their
// plans, report and artifacts, and the accepted command sequence.

import { api, download, getText, watchEvents } from './api.js';
import { fill, h, isoAt, num, parseValue, select, showProblem, time, valueText } from './dom.js';
import { createTimeline, duration, shift } from './timeline.js';
import { loadMargins } from './margins.js';
import { compareSection } from './compare.js';

/** The seven stages of SPEC §4, in order. */
const STAGES = [
  ['operation_planning', 'Operation planning'],
  ['coarse_behaviors', 'Coarse behavior sequence'],
  ['instruction_generation', 'Multi-branch instruction generation'],
  ['instruction_expansion', 'Virtual instruction expansion'],
  ['problem_construction', 'Problem construction'],
  ['solving', 'Solving'],
  ['consistency_analysis', 'Consistency analysis'],
];
const OTHER = {
  awaiting_revision: 'Awaiting revision',
  accepted: 'Accepted',
  cancelled: 'Cancelled',
  failed: 'Failed',
};
const LABEL = { ...Object.fromEntries(STAGES), ...OTHER };
const NUMBER = Object.fromEntries(STAGES.map(([s], i) => [s, i + 1]));
const POLL_MS = 2000;
/** How often an accepted session is read again (its event stream has ended, but sign-offs
 * and telemetry from other clients still come). */
const ACCEPTED_POLL_MS = 3000;

function stageName(stage) {
  return NUMBER[stage] ? `${NUMBER[stage]}. ${LABEL[stage]}` : (LABEL[stage] ?? stage);
}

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
      this.setSession(await api('GET', this.base));
    } catch (err) {
      showProblem(this.el.error, err);
      return;
    }
    try {
      this.job = await api('GET', `/api/v1/jobs/${this.session.job_id}`);
      const lib = await api('GET', `/api/v1/libraries/${this.job.library.id}`);
      this.library = lib.body;
      this.render();
      this.loadIterations();
    } catch (err) {
      showProblem(this.el.error, err);
    }
    // Also for a finished session: the stream replays its event log, then ends.
    this.watch();
  }

  close() {
    this.closed = true;
    this.watcher?.close();
    clearInterval(this.poller);
    clearTimeout(this.pending);
  }

  // --- Live updates ------------------------------------------------------------------------

  watch() {
    this.watcher = watchEvents(`${this.base}/events`, {
      onEvent: (kind, data, id) => this.onEvent(kind, data, id),
      onMode: (mode) => {
        if (this.closed && mode !== 'closed') return;
        this.mode = mode;
        if (mode === 'down' && this.session?.status === 'finished') {
          // The stream ended with the session: every event was sent, no more will come.
          this.watcher?.close();
          return;
        }
        // While the stream is down, poll the session so that no change is missed.
        this.setPoll(mode === 'down' ? POLL_MS : this.afterEnd());
        this.renderLive();
      },
    });
  }

  onEvent(kind, data, id) {
    this.events.push({ id, kind, data });
    if (this.events.length > 300) this.events.shift();
    this.renderEvents();
    if (kind === 'planner_progress') {
      this.progress = { ...data, at: new Date().toISOString() };
      this.renderLive();
    } else if (kind === 'report_ready') {
      // A new iteration's report is shown; a replayed one (the stream starts with the log)
      // leaves the selection where it is.
      const newest = Math.max(0, ...(this.iterations ?? []).map((i) => i.number));
      if (this.selected === null || (data.iteration ?? 0) >= newest) this.selected = data.iteration ?? this.selected;
      this.loadIterations();
    } else {
      this.scheduleRefresh();
    }
  }

  scheduleRefresh() {
    if (this.pending) return;
    this.pending = setTimeout(() => {
      this.pending = null;
      this.refresh();
    }, 60);
  }

  async refresh() {
    if (this.closed) return;
    try {
      this.setSession(await api('GET', this.base));
    } catch (err) {
      showProblem(this.el.error, err);
    }
  }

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
    if (prev && (prev.iteration !== s.iteration || prev.stage !== s.stage)) this.loadIterations();
    // Accepted is not the end: a sign-off or a telemetry report moves the revision, and a
    // round planned from telemetry leaves `accepted` and may come back with other commands.
    if (s.stage === 'accepted') {
      if (this.commandsRevision !== s.revision) this.loadCommands();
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

  // --- Operator actions --------------------------------------------------------------------

  /** Sends `event` with the revision on screen; a 409 is shown and the view refreshed. */
  async act(event, what) {
    if (this.busy) return;
    const revision = this.session.revision;
    this.focusKey = document.activeElement?.dataset?.key ?? null;
    this.busy = true;
    this.el.panel.disabled = true;
    this.el.panel.setAttribute('aria-busy', 'true');
    showProblem(this.el.error, null);
    fill(this.el.note);
    try {
      const s = await api('POST', `${this.base}/actions`, { revision, event });
      fill(this.el.note, `${what}: applied at revision ${revision}; the session is at revision ${s.revision}.`);
      this.setSession(s);
    } catch (err) {
      const extra =
        err.code === 'stale_revision'
          ? `Your action was based on revision ${revision}, but the session is at revision ` +
            `${err.details?.current ?? '?'}: someone (or a worker) changed it first. Nothing was applied. ` +
            'The view now shows the current session: check it and act again.'
          : null;
      showProblem(this.el.error, err, extra);
      this.el.error.scrollIntoView({ block: 'nearest' });
      await this.refresh();
    } finally {
      this.busy = false;
      this.el.panel.disabled = false;
      this.el.panel.removeAttribute('aria-busy');
      this.restoreFocus();
    }
  }

  /** After an action, focus the same control again, or else the panel (keyboard users). */
  restoreFocus() {
    if (!this.focusKey) return;
    const el = this.el.panel.querySelector(`[data-key="${CSS.escape(this.focusKey)}"]`);
    this.focusKey = null;
    if (el && !el.disabled) el.focus();
    else this.el.panel.focus({ preventScroll: true });
  }

  // --- Rendering ---------------------------------------------------------------------------

  render() {
    const s = this.session;
    if (!s) return;
    this.renderStepper(s);
    this.renderFacts(s);
    this.renderLive();
    // Drawn again only when another report came (polling must not replace what is read).
    const reports = s.state?.reconciliations?.length ?? 0;
    if (reports !== this.telemetryShown) {
      this.telemetryShown = reports;
      fill(this.el.telemetry, this.reconciliationBox());
    }
    // The panel holds the operator's unsent edits: draw it again only when the session moved.
    const key = `${s.revision}/${s.status}/${this.library ? 'lib' : ''}`;
    if (key !== this.panelKey) {
      this.panelKey = key;
      this.renderPanel(s);
    }
  }

  renderStepper(s) {
    const at = NUMBER[s.stage];
    const pastSeven = s.stage === 'awaiting_revision' || s.stage === 'accepted';
    const steps = STAGES.map(([stage, label], i) => {
      const n = i + 1;
      const state = stage === s.stage ? 'current' : (at && n < at) || (pastSeven && s.state?.has_fine_plan) ? 'done' : 'todo';
      return [stage, `${n}. ${label}`, state];
    });
    steps.push(['awaiting_revision', OTHER.awaiting_revision, s.stage === 'awaiting_revision' ? 'current' : 'todo']);
    const end = ['accepted', 'cancelled', 'failed'].includes(s.stage) ? s.stage : 'accepted';
    steps.push([end, OTHER[end], s.stage === end ? 'current' : 'todo']);
    const words = { done: 'done', current: 'current stage', todo: 'not reached' };
    fill(
      this.el.stepper,
      steps.map(([stage, label, state]) =>
        h(
          'li',
          { class: `${state} ${stage}`, 'aria-current': state === 'current' ? 'step' : null, dataset: { stage } },
          h('span', { class: 'step-label' }, label),
          h('span', { class: 'visually-hidden' }, ` (${words[state]})`),
        ),
      ),
    );
  }

  renderFacts(s) {
    const wf = s.waiting_for;
    const lib = this.job?.library;
    const fact = (term, ...value) => [h('dt', null, term), h('dd', null, ...value)];
    fill(
      this.el.facts,
      fact('Stage', h('strong', { id: 'session-stage' }, stageName(s.stage)), ' ', h('code', null, s.stage)),
      fact('Status', h('span', { id: 'session-status' }, s.status)),
      fact('Revision', h('span', { id: 'session-revision' }, String(s.revision))),
      fact('Iteration', h('span', { id: 'session-iteration' }, String(s.iteration)), s.state?.max_iterations ? ` (limit ${s.state.max_iterations})` : ''),
      fact(
        'Waiting for',
        wf
          ? [wf.kind === 'worker' ? 'a worker (the stage runs by itself)' : 'the operator', ': ', wf.actions.map((a) => h('code', null, a)).flatMap((c, i) => (i ? [', ', c] : [c]))]
          : 'nothing (finished)',
      ),
      fact('Job', this.job ? [this.job.name ?? '(no name)', ' ', h('code', null, this.job.id)] : h('code', null, s.job_id)),
      lib && fact('Library', `${lib.name} ${lib.version}`),
      this.job && fact('Scenario start', time(this.job.scenario?.start)),
      fact('Created', time(s.created_at)),
      fact('Updated', time(s.updated_at)),
      fact(
        'Last error',
        s.last_error
          ? h('span', { class: 'problem-inline' }, h('code', null, s.last_error.code ?? 'error'), ': ', s.last_error.message ?? JSON.stringify(s.last_error))
          : 'none',
      ),
    );
  }

  renderLive() {
    const modes = {
      connecting: 'connecting to the event stream…',
      live: 'live (server-sent events)',
      down: `the event stream is down, reconnecting; polling every ${POLL_MS / 1000} s meanwhile`,
      closed: 'stream closed (the session is finished)',
    };
    const p = this.progress;
    fill(
      this.el.live,
      'Updates: ',
      modes[this.mode] ?? this.mode,
      this.session?.status === 'running' && [
        ' — ',
        h('span', { class: 'running' }, `${stageName(this.session.stage)} is running`),
        p &&
          ` — planner: ${p.expanded ?? '?'} states expanded, ${p.generated ?? '?'} generated` +
            (p.best !== undefined && p.best !== null ? `, best ${typeof p.best === 'number' ? num(p.best, 3) : JSON.stringify(p.best)}` : '') +
            ` (at ${p.at})`,
      ],
    );
  }

  renderEvents() {
    fill(this.el.eventCount, `(${this.events.length})`);
    const describe = ({ kind, data }) => {
      if (kind === 'stage') return `stage ${data.stage} (${data.status}), revision ${data.revision}, iteration ${data.iteration}`;
      if (kind === 'report_ready') return `report of iteration ${data.iteration}: ${data.consistent ? 'consistent' : 'inconsistent'}`;
      if (kind === 'planner_progress') return `planner: ${data.expanded} expanded, ${data.generated} generated`;
      return `${kind}: ${JSON.stringify(data)}`;
    };
    fill(
      this.el.events,
      this.events
        .slice()
        .reverse()
        .map((e) => h('li', null, h('code', null, `#${e.id}`), ' ', describe(e))),
    );
  }

  renderPanel(s) {
    const actions = s.waiting_for?.actions ?? [];
    const can = (a) => actions.includes(a);
    let body;
    if (s.status === 'running') body = this.runningPanel(s);
    else if (s.stage === 'operation_planning') body = this.operationsPanel(s, can);
    else if (s.stage === 'coarse_behaviors') body = this.behaviorsPanel(s, can);
    else if (s.stage === 'awaiting_revision') body = this.revisionPanel(s, can);
    else body = this.finishedPanel(s);
    fill(
      this.el.panel,
      h('legend', null, `Operator actions — ${stageName(s.stage)}`),
      body,
      compareSection(this, s),
      can('cancel') &&
        h(
          'p',
          { class: 'cancel' },
          h(
            'button',
            {
              type: 'button',
              class: 'danger',
              dataset: { key: 'cancel' },
              onclick: () => {
                if (confirm('Cancel this session? A cancelled session cannot go on.')) this.act({ type: 'cancel' }, 'Cancel');
              },
            },
            'Cancel session',
          ),
        ),
    );
  }

  proceedButton(label) {
    return h(
      'p',
      { class: 'proceed' },
      h('button', { type: 'button', class: 'primary', dataset: { key: 'proceed' }, onclick: () => this.act({ type: 'proceed' }, 'Proceed') }, label),
    );
  }

  runningPanel(s) {
    return h(
      'p',
      null,
      `${stageName(s.stage)} runs in a worker; the view follows it. `,
      'Stages 3 to 7 run by themselves; the session waits for you again at stage 2 edits, for revision, or when it is accepted.',
    );
  }

  // Stage 1: operations, their options, parameters and order.
  operationsPanel(s, can) {
    const ops = s.state?.operations?.operations ?? [];
    const defs = new Map((this.library?.operations ?? []).map((o) => [o.name, o]));
    const setOps = (list, what) =>
      this.act(
        {
          type: 'set_operations',
          operations: list.map((o) => ({ operation: o.operation, option: o.option, params: o.params ?? {} })),
        },
        what,
      );
    const move = (i, d) => {
      const list = ops.slice();
      [list[i], list[i + d]] = [list[i + d], list[i]];
      setOps(list, `Move operation ${i + 1}`);
    };
    const rows = ops.map((op, i) => {
      const n = i + 1;
      const def = defs.get(op.operation);
      const options = def?.options?.map((o) => o.name) ?? [op.option];
      const desc = def?.options?.find((o) => o.name === op.option)?.description;
      const optionSelect = select({ 'aria-label': `Option of operation ${n}`, dataset: { key: `opt-${i}` }, disabled: !can('choose_option') }, options, op.option);
      const names = [...new Set([...(def?.params ?? []).map((p) => p.name), ...Object.keys(op.params ?? {})])];
      return h(
        'tr',
        { dataset: { operation: String(i) } },
        h('td', null, String(n)),
        h('td', null, h('strong', null, op.operation), def?.goal && h('div', { class: 'hint' }, def.goal)),
        h(
          'td',
          null,
          h(
            'div',
            { class: 'inline' },
            optionSelect,
            can('choose_option') &&
              h(
                'button',
                {
                  type: 'button',
                  dataset: { key: `choose-${i}` },
                  'aria-label': `Choose option for operation ${n}`,
                  onclick: () => this.act({ type: 'choose_option', operation: i, option: optionSelect.value }, `Option of operation ${n}`),
                },
                'Choose',
              ),
          ),
          desc && h('div', { class: 'hint' }, desc),
        ),
        h(
          'td',
          null,
          names.length === 0 ? '—' : names.map((name) => this.valueEditor({
            label: `Parameter ${name} of operation ${n}`,
            key: `op-${i}-${name}`,
            name,
            value: op.params?.[name],
            enabled: can('set_parameter'),
            onset: (value) => this.act({ type: 'set_parameter', operation: i, name, value }, `Parameter ${name} of operation ${n}`),
          })),
        ),
        can('set_operations') &&
          h(
            'td',
            { class: 'order' },
            h('button', { type: 'button', disabled: i === 0, dataset: { key: `op-up-${i}` }, 'aria-label': `Move operation ${n} up`, onclick: () => move(i, -1) }, 'Up'),
            h('button', { type: 'button', disabled: i === ops.length - 1, dataset: { key: `op-down-${i}` }, 'aria-label': `Move operation ${n} down`, onclick: () => move(i, 1) }, 'Down'),
            h(
              'button',
              { type: 'button', dataset: { key: `op-remove-${i}` }, 'aria-label': `Remove operation ${n}`, onclick: () => setOps(ops.filter((_, j) => j !== i), `Remove operation ${n}`) },
              'Remove',
            ),
          ),
      );
    });
    return [
      h(
        'p',
        { class: 'hint' },
        'Design the operations top down: each operation’s option (which sets the branch points of its behaviors) ',
        'and parameters, and their logical order. Every change is sent at once with the revision shown above. ',
        'Then proceed: the system makes each behavior concrete (stage 2).',
      ),
      h(
        'table',
        { class: 'operations' },
        h('caption', null, `Operation plan (${ops.length} operations)`),
        h(
          'thead',
          null,
          h(
            'tr',
            null,
            ['#', 'Operation', 'Option', 'Parameters'].map((t) => h('th', { scope: 'col' }, t)),
            can('set_operations') && h('th', { scope: 'col' }, 'Order'),
          ),
        ),
        h('tbody', null, rows),
      ),
      can('set_operations') && this.addOperation(ops, defs, setOps),
      can('proceed') && this.proceedButton('Proceed to stage 2: coarse behavior sequence'),
    ];
  }

  /** The form to append an operation of the library (with its parameters) to the plan. */
  addOperation(ops, defs, setOps) {
    const names = [...defs.keys()];
    if (names.length === 0) return null;
    const params = h('div', { class: 'add-params' });
    const kind = select({ id: 'add-operation', dataset: { key: 'add-operation' } }, names, names[0]);
    const option = h('select', { id: 'add-option' });
    const showParams = () => {
      const def = defs.get(kind.value);
      fill(option, (def.options ?? []).map((o) => h('option', { value: o.name, selected: o.name === def.default_option }, o.name)));
      fill(
        params,
        (def.params ?? []).map((p) =>
          h(
            'label',
            { class: 'param' },
            `${p.name} `,
            h('input', { name: p.name, value: p.default === undefined ? '' : valueText(p.default), size: 8, spellcheck: 'false' }),
          ),
        ),
      );
    };
    kind.addEventListener('change', showParams);
    showParams();
    const add = () => {
      const values = {};
      for (const input of params.querySelectorAll('input')) {
        if (input.value.trim() !== '') values[input.name] = parseValue(input.value);
      }
      setOps([...ops, { operation: kind.value, option: option.value, params: values }], `Add operation ${kind.value}`);
    };
    return h(
      'div',
      { class: 'add-operation inline' },
      h('label', { for: 'add-operation' }, 'Add an operation'),
      kind,
      h('label', { for: 'add-option' }, 'option'),
      option,
      params,
      h('button', { type: 'button', dataset: { key: 'add' }, onclick: add }, 'Add operation'),
    );
  }

  /** An input for a parameter or branch value, with its Set button (or the value as text). */
  valueEditor({ label, key, name, value, enabled, onset }) {
    if (!enabled) return h('div', { class: 'param' }, h('code', null, name), ' = ', h('code', null, value === undefined ? '—' : valueText(value)));
    const input = h('input', {
      'aria-label': label,
      value: value === undefined ? '' : valueText(value),
      size: 8,
      spellcheck: 'false',
      dataset: { key: `${key}-input` },
      onkeydown: (e) => {
        if (e.key === 'Enter') {
          e.preventDefault();
          onset(parseValue(input.value));
        }
      },
    });
    return h(
      'div',
      { class: 'param' },
      h('span', { class: 'param-name' }, name),
      input,
      h('button', { type: 'button', dataset: { key: `${key}-set` }, 'aria-label': `Set ${label.charAt(0).toLowerCase()}${label.slice(1)}`, onclick: () => onset(parseValue(input.value)) }, 'Set'),
    );
  }

  // Stage 2: the expanded behavior sequence.
  behaviorsPanel(s, can) {
    const list = s.state?.behaviors?.behaviors ?? [];
    const defs = new Map((this.library?.behaviors ?? []).map((b) => [b.name, b]));
    const ids = list.map((b) => b.id);
    const move = (i, d) => {
      const order = ids.slice();
      [order[i], order[i + d]] = [order[i + d], order[i]];
      this.act({ type: 'reorder', order }, `Move ${ids[i]}`);
    };
    const rows = list.map((b, i) => {
      const def = defs.get(b.behavior);
      const from = b.inserted
        ? 'inserted by the system'
        : `operation ${b.operation_index === null || b.operation_index === undefined ? '?' : b.operation_index + 1} ${b.operation}` + (b.option ? ` (${b.option})` : '');
      return h(
        'tr',
        { dataset: { behavior: b.id } },
        h('td', null, String(i + 1)),
        h('td', null, h('code', null, b.id)),
        h('td', null, h('strong', null, b.behavior), def?.description && h('div', { class: 'hint' }, def.description)),
        h('td', null, from),
        h(
          'td',
          null,
          Object.keys(b.params ?? {}).length === 0
            ? '—'
            : Object.entries(b.params).map(([name, value]) => this.valueEditor({
                label: `Parameter ${name} of ${b.id}`,
                key: `bp-${b.id}-${name}`,
                name,
                value,
                enabled: can('set_behavior_parameter'),
                onset: (v) => this.act({ type: 'set_behavior_parameter', behavior: b.id, name, value: v }, `Parameter ${name} of ${b.id}`),
              })),
        ),
        h(
          'td',
          null,
          Object.keys(b.branches ?? {}).length === 0
            ? '—'
            : Object.entries(b.branches).map(([name, value]) => this.valueEditor({
                label: `Branch point ${name} of ${b.id}`,
                key: `br-${b.id}-${name}`,
                name,
                value,
                enabled: can('set_branch'),
                onset: (v) => this.act({ type: 'set_branch', behavior: b.id, name, value: v }, `Branch point ${name} of ${b.id}`),
              })),
        ),
        can('reorder') &&
          h(
            'td',
            { class: 'order' },
            h('button', { type: 'button', disabled: i === 0, dataset: { key: `up-${b.id}` }, 'aria-label': `Move ${b.id} up`, onclick: () => move(i, -1) }, 'Up'),
            h('button', { type: 'button', disabled: i === list.length - 1, dataset: { key: `down-${b.id}` }, 'aria-label': `Move ${b.id} down`, onclick: () => move(i, 1) }, 'Down'),
          ),
      );
    });
    return [
      h(
        'p',
        { class: 'hint' },
        'The coarse behavior sequence: every behavior made concrete from the chosen options (branch points and parameters set). ',
        'Review it, adjust what the stage allows, then proceed: stages 3 to 7 run by themselves.',
      ),
      h(
        'table',
        { class: 'behaviors' },
        h('caption', null, `Coarse behavior sequence (${list.length} behaviors)`),
        h(
          'thead',
          null,
          h(
            'tr',
            null,
            ['#', 'Id', 'Behavior', 'From', 'Parameters', 'Branch points'].map((t) => h('th', { scope: 'col' }, t)),
            can('reorder') && h('th', { scope: 'col' }, 'Order'),
          ),
        ),
        h('tbody', null, rows),
      ),
      can('proceed') && this.proceedButton('Proceed to stages 3–7: instructions, expansion, PDDL, solving, consistency'),
    ];
  }

  // After stage 5, 6 or 7: the operator revises the top-level plan, or accepts the fine plan.
  revisionPanel(s, can) {
    const inf = s.state?.infeasibility;
    const report = s.state?.report;
    const hasFine = Boolean(s.state?.has_fine_plan);
    const why = [];
    if (inf) {
      why.push(
        h('p', null, h('strong', null, 'No plan: '), inf.summary ?? ''),
        h(
          'ul',
          { class: 'reasons' },
          (inf.reasons ?? []).map((r) =>
            h(
              'li',
              { class: 'inconsistent' },
              r.constraint && [h('code', null, r.constraint), ' '],
              r.message,
              r.suggestion && h('div', { class: 'hint' }, 'Suggestion: ', r.suggestion),
            ),
          ),
        ),
      );
    }
    if (report && !report.consistent) {
      why.push(
        h(
          'p',
          null,
          h('strong', null, 'The fine plan is not consistent with the coarse plan'),
          ` (${(report.items ?? []).length} difference${(report.items ?? []).length === 1 ? '' : 's'}, see the report of iteration ${s.iteration} below); `,
          report.fixable ? 'the automatic iterations reached their limit.' : 'they cannot be reconciled automatically.',
        ),
      );
    }
    return [
      why.length ? why : h('p', null, 'The session waits for your decision.'),
      h(
        'p',
        { class: 'buttons' },
        can('accept') &&
          h(
            'button',
            {
              type: 'button',
              class: 'primary',
              disabled: !hasFine,
              dataset: { key: 'accept' },
              'aria-describedby': hasFine ? null : 'accept-why',
              onclick: () => this.act({ type: 'accept' }, 'Accept'),
            },
            'Accept the fine plan',
          ),
        can('revise') &&
          h('button', { type: 'button', dataset: { key: 'revise-1' }, onclick: () => this.act({ type: 'revise', to: 'operation_planning' }, 'Revise from stage 1') }, 'Revise from stage 1 (operations)'),
        can('revise') &&
          h(
            'button',
            { type: 'button', disabled: !s.state?.behaviors, dataset: { key: 'revise-2' }, onclick: () => this.act({ type: 'revise', to: 'coarse_behaviors' }, 'Revise from stage 2') },
            'Revise from stage 2 (behaviors)',
          ),
      ),
      can('accept') && !hasFine && h('p', { id: 'accept-why', class: 'hint' }, 'There is no fine plan to accept: revise the plan.'),
    ];
  }

  finishedPanel(s) {
    if (s.stage === 'accepted') {
      return h(
        'p',
        null,
        `Accepted: the fine plan of iteration ${s.iteration} is the result. Its command sequence and its sign-off for uplink are below.`,
      );
    }
    if (s.stage === 'failed') {
      return h('p', null, 'A stage failed: ', s.state?.failure ? h('code', null, JSON.stringify(s.state.failure)) : 'see the last error above.');
    }
    if (s.stage === 'cancelled') return h('p', null, 'The session was cancelled.');
    return h('p', null, `No operator action applies in ${stageName(s.stage)}.`);
  }

  // --- Iterations --------------------------------------------------------------------------

  async loadIterations() {
    // Answers may come back out of order (two events in quick succession): only the latest
    // call's answer is shown, or an older list, without the newest iteration, would choose
    // an older one.
    const call = (this.iterationsCall = (this.iterationsCall ?? 0) + 1);
    let list;
    try {
      list = await api('GET', `${this.base}/iterations`);
    } catch (err) {
      if (call === this.iterationsCall) {
        this.drawnKey = null;
        showProblem(this.el.iterDetail, err);
      }
      return;
    }
    if (call !== this.iterationsCall) return;
    this.iterations = list.items;
    const numbers = this.iterations.map((i) => i.number);
    if (!numbers.includes(this.selected)) this.selected = numbers[numbers.length - 1] ?? null;
    this.renderIterList();
    if (this.selected !== null) this.loadIteration(this.selected);
    else {
      this.drawnKey = null;
      fill(this.el.iterDetail, h('p', { class: 'hint' }, 'No iteration yet: the first starts at stage 5.'));
    }
  }

  renderIterList() {
    fill(
      this.el.iterList,
      this.iterations.length > 0 &&
        h(
          'div',
          { class: 'inline', role: 'group', 'aria-label': 'Choose an iteration' },
          this.iterations.map((it) =>
            h(
              'button',
              {
                type: 'button',
                'aria-pressed': String(it.number === this.selected),
                onclick: () => {
                  this.selected = it.number;
                  this.renderIterList();
                  this.loadIteration(it.number);
                },
              },
              `Iteration ${it.number}`,
            ),
          ),
        ),
    );
  }

  async loadIteration(n) {
    const numbers = this.iterations.map((i) => i.number);
    // The iteration to compare with: the operator's choice, else the one before.
    let from = numbers.includes(this.diffFrom) && this.diffFrom !== n ? this.diffFrom : null;
    if (from === null) from = numbers.filter((k) => k < n).pop() ?? numbers.find((k) => k !== n) ?? null;
    // Nothing new (an event replayed, a refresh): keep what is shown, with its zoom and focus.
    const summaryOf = (k) => this.iterations.find((i) => i.number === k);
    const key = `${n}/${summaryOf(n)?.updated_at}/${from}/${summaryOf(from)?.updated_at}`;
    // Only the latest call draws, and a call for what is already drawn draws nothing and
    // stops any call still on its way: replayed report events switch the selection back and
    // forth, and each drawing replaces the view under the operator's zoom and focus.
    if (key === this.drawnKey && this.el.iterDetail.isConnected) {
      this.iterationCall = (this.iterationCall ?? 0) + 1;
      this.pendingKey = null;
      return;
    }
    if (key === this.pendingKey) return;
    this.pendingKey = key;
    const call = (this.iterationCall = (this.iterationCall ?? 0) + 1);
    const timelineOf = (k) =>
      api('GET', `${this.base}/iterations/${k}/timeline`).catch((err) => ({ error: err }));
    let it;
    let tl;
    let before;
    let beforeReport;
    let causes;
    try {
      [it, tl, before, beforeReport, causes] = await Promise.all([
        api('GET', `${this.base}/iterations/${n}`),
        timelineOf(n),
        from === null ? null : timelineOf(from),
        from === null ? null : api('GET', `${this.base}/iterations/${from}/report`).catch(() => null),
        // The server's diff, with a cause for every change (only against an earlier iteration).
        from === null || from >= n ? null : api('GET', `${this.base}/iterations/${n}/diff?against=${from}`).catch(() => null),
      ]);
    } catch (err) {
      if (call !== this.iterationCall) return;
      this.pendingKey = null;
      this.drawnKey = null;
      showProblem(this.el.iterDetail, err);
      return;
    }
    if (call !== this.iterationCall) return;
    this.pendingKey = null;
    if (n !== this.selected || this.closed) return;
    this.drawnKey = key;
    const keepFocus = this.el.iterDetail.contains(document.activeElement) ? document.activeElement.id : null;
    // A new drawing of the same iteration keeps the operator's range, opened bars and focus
    // (taken before the old view leaves the page, with the focus on it).
    const kept = this.timeline && this.timelineOf === n ? this.timeline.keep() : null;
    const summary = this.iterations.find((i) => i.number === n);
    const origin = this.job?.scenario?.start;
    const flagged = new Set((it.report?.items ?? []).map((i) => i.behavior_id));
    const viewer = h('div', { class: 'viewer', hidden: true });
    const tlRoot = h('div', { class: 'tl-root' });
    const marginsRoot = h('p', { class: 'margins', 'data-testid': 'margins' });
    const risk = new Map();
    const diff = before && !before.error && tl && !tl.error ? diffOf(before, tl, beforeReport, it.report) : null;
    const marks = new Map();
    for (const r of diff?.rows ?? []) if (r.kind !== 'same' && r.kind !== 'removed') marks.set(r.id, `diff-${r.kind}`);
    fill(
      this.el.iterDetail,
      h('h4', { id: 'iteration-h' }, `Iteration ${n}`),
      h('p', { class: 'hint' }, 'Created ', time(it.created_at), ', last written ', time(it.updated_at), '.'),
      this.artifactLinks(n, summary?.artifacts ?? [], viewer),
      viewer,
      h(
        'section',
        { class: 'plan-time', 'aria-labelledby': 'plan-time-h' },
        h('h5', { id: 'plan-time-h' }, `The plan in time — iteration ${n}`),
        h(
          'p',
          { class: 'hint' },
          'Wheel or + / − zoom, drag or ← / → pan, Home shows the whole plan (focus the timeline first). ',
          'Tab reaches the bars; ← / → move between them; Enter or a click shows a behavior’s virtual instructions. ',
          'Hover or focus shows times, duration, energy and parameters. ',
          h('a', { href: '#fine-plan-table' }, 'The same plan as a table'),
          '.',
        ),
        tlRoot,
        marginsRoot,
      ),
      this.reportView(it.report),
      this.diffView(n, from, diff, before, causes),
      this.finePlanView(it.fine_plan, origin, flagged),
      it.planner_output && this.plannerView(it.planner_output),
      it.coarse_plan && this.coarsePlanView(it.coarse_plan, origin),
    );
    if (tl?.error) {
      showProblem(tlRoot, tl.error);
    } else if (tl) {
      this.timeline = createTimeline(tlRoot, tl, {
        compare: diff ? { data: before, label: `Iteration ${from}` } : null,
        marks,
        onSelect: (id) => this.markBehavior(id),
        classOf: (id) => risk.get(id),
      });
      this.timelineOf = n;
      if (kept) this.timeline.restore(kept);
      const tlc = this.timeline;
      if (this.session?.stage === 'accepted' && it.fine_plan) loadMargins(marginsRoot, this.base, n, risk, () => tlc.redraw());
      else marginsRoot.hidden = true;
    }
    if (keepFocus && document.getElementById(keepFocus)) document.getElementById(keepFocus).focus();
  }

  /** Marks behavior `id` in the report, the diff and the fine plan table (chosen on the timeline). */
  markBehavior(id) {
    for (const el of this.el.iterDetail.querySelectorAll('tr.selected')) el.classList.remove('selected');
    for (const el of this.el.iterDetail.querySelectorAll(`tr[data-behavior="${CSS.escape(id)}"]`)) el.classList.add('selected');
  }

  /** Highlights behavior `id` on the timeline (a finding or a diff row chosen). */
  showOnTimeline(id) {
    this.markBehavior(id);
    this.timeline?.select(id);
    this.timeline?.svg.scrollIntoView({ block: 'nearest' });
  }

  diffView(n, from, diff, before, causes) {
    const numbers = this.iterations.map((i) => i.number);
    const section = h('section', { class: 'iteration-diff', 'data-testid': 'iteration-diff', 'aria-labelledby': 'diff-h' }, h('h5', { id: 'diff-h' }, 'What changed between iterations'));
    if (numbers.length < 2) {
      section.append(h('p', { class: 'hint' }, 'Only one iteration so far: nothing to compare.'));
      return section;
    }
    const pick = select(
      { id: 'diff-from', onchange: (e) => { this.diffFrom = Number(e.target.value); this.loadIteration(this.selected); } },
      numbers.filter((k) => k !== n).map((k) => [String(k), `Iteration ${k}`]),
      String(from),
    );
    const to = select(
      {
        id: 'diff-to',
        onchange: (e) => {
          this.diffFrom = from;
          this.selected = Number(e.target.value);
          this.renderIterList();
          this.loadIteration(this.selected);
        },
      },
      numbers.map((k) => [String(k), `Iteration ${k}`]),
      String(n),
    );
    section.append(
      h(
        'div',
        { class: 'inline' },
        h('label', { for: 'diff-from' }, 'Compare'),
        pick,
        h('label', { for: 'diff-to' }, 'with'),
        to,
        h('span', { class: 'hint' }, '(the second is the iteration shown on the timeline; the first is drawn there as its own lane)'),
      ),
    );
    if (before?.error) {
      section.append(h('div', null, h('p', null, `Iteration ${from} has no timeline:`)), h('div', null));
      showProblem(section.lastChild, before.error);
      return section;
    }
    if (!diff) {
      section.append(h('p', { class: 'hint' }, 'No fine plan to compare.'));
      return section;
    }
    const counts = { added: 0, removed: 0, changed: 0, coarse: 0, same: 0 };
    for (const r of diff.rows) counts[r.kind]++;
    const fmtE = (x) => (typeof x === 'number' ? num(x, 2) : '—');
    const rows = diff.rows.filter((r) => r.kind !== 'same');
    const changes = causes?.changes ?? [];
    const byItem = new Map();
    for (const c of changes) byItem.set(c.item, [...(byItem.get(c.item) ?? []), c]);
    const kindText = { added: 'added', removed: 'removed', changed: 'fine plan shifted / changed', coarse: 'coarse plan only' };
    const verdict = (r) => (r ? `${r.consistent ? 'consistent' : 'inconsistent'} (${(r.items ?? []).length} finding${(r.items ?? []).length === 1 ? '' : 's'})` : 'no report');
    const finding = (f) => h('li', null, h('code', null, f.behavior_id), ` ${f.field}${f.instruction ? ` (${f.instruction})` : ''}: ${f.message}`);
    section.append(
      h(
        'p',
        { id: 'diff-summary', 'data-from': String(from), 'data-to': String(n) },
        `Iteration ${from} → iteration ${n}: ${counts.added} added, ${counts.removed} removed, ${counts.changed} shifted or changed in the fine plan, `,
        `${counts.coarse} changed in the coarse plan only, ${counts.same} unchanged (shifts under ${DIFF_MS / 1000} s and ${DIFF_ENERGY} % ignored). Makespan ${diff.makespan}. `,
        `Report: ${verdict(diff.reports[0])} → ${verdict(diff.reports[1])}.`,
      ),
      (diff.resolved.length > 0 || diff.found.length > 0) &&
        h(
          'div',
          { class: 'diff-findings cols2' },
          h('div', null, h('h6', null, `Findings of iteration ${from} gone in ${n} (${diff.resolved.length})`), h('ul', { id: 'diff-resolved' }, diff.resolved.slice(0, 30).map(finding), diff.resolved.length > 30 && h('li', null, `… ${diff.resolved.length - 30} more`))),
          h('div', null, h('h6', null, `New findings in iteration ${n} (${diff.found.length})`), h('ul', { id: 'diff-found' }, diff.found.slice(0, 30).map(finding), diff.found.length > 30 && h('li', null, `… ${diff.found.length - 30} more`))),
        ),
      rows.length > 0 &&
        h(
          'div',
          { class: 'scroll-x' },
          h(
          'table',
          { class: 'diff-table' },
          h('caption', null, `Behaviors that differ, iteration ${from} beside iteration ${n}`),
          h(
            'thead',
            null,
            h(
              'tr',
              null,
              ['Behavior', 'Change', `Start (it. ${from})`, `Start (it. ${n})`, 'Start shift', `Duration (it. ${from})`, `Duration (it. ${n})`, 'Duration change', `Energy at end (it. ${from})`, `Energy at end (it. ${n})`, 'Energy change', 'Coarse start shift', 'Coarse duration change', 'Why'].map((t) =>
                h('th', { scope: 'col' }, t),
              ),
            ),
          ),
          h(
            'tbody',
            null,
            rows.map((r) =>
              h(
                'tr',
                { class: `diff-${r.kind}`, 'data-testid': 'diff-row', dataset: { behavior: r.id, kind: r.kind } },
                h(
                  'td',
                  null,
                  r.kind === 'removed'
                    ? h('code', null, r.id)
                    : h('button', { type: 'button', class: 'linkish', 'aria-label': `Show ${r.id} on the timeline`, onclick: () => this.showOnTimeline(r.id) }, r.id),
                  ' ',
                  (r.b ?? r.a).behavior,
                  (r.b ?? r.a).inserted ? ' (inserted)' : '',
                ),
                h('td', null, kindText[r.kind] ?? r.kind),
                h('td', null, r.a ? shortTime(r.a.start) : '—'),
                h('td', null, r.b ? shortTime(r.b.start) : '—'),
                h('td', { class: 'n' }, r.a && r.b ? shift(r.dStart) : '—'),
                h('td', { class: 'n' }, r.a ? duration(r.durA) : '—'),
                h('td', { class: 'n' }, r.b ? duration(r.durB) : '—'),
                h('td', { class: 'n' }, r.a && r.b ? shift(r.durB - r.durA) : '—'),
                h('td', { class: 'n' }, fmtE(r.a?.energy_end)),
                h('td', { class: 'n' }, fmtE(r.b?.energy_end)),
                h('td', { class: 'n' }, r.a && r.b ? `${r.dEnergy >= 0 ? '+' : '−'}${num(Math.abs(r.dEnergy), 2)}` : '—'),
                h('td', { class: 'n' }, r.coarse ? shift(r.coarse.dStart) : '—'),
                h('td', { class: 'n' }, r.coarse ? shift(r.coarse.dDuration) : '—'),
                h('td', { class: 'why' }, (byItem.get(r.id) ?? []).map((c) => c.cause).join(' ') || '—'),
              ),
            ),
          ),
          ),
        ),
      changes.length > 0 &&
        h(
          'div',
          { class: 'diff-causes', 'data-testid': 'diff-causes' },
          h('h6', null, `Every change from iteration ${causes.from} to ${causes.to}, and why (${changes.length})`),
          h(
            'ul',
            null,
            changes.slice(0, 200).map((c) =>
              h('li', { dataset: { item: c.item, field: c.field } }, h('code', null, c.item), ' ', h('span', { class: 'field' }, c.field.replace(/_/g, ' ')), ': ', c.cause),
            ),
            changes.length > 200 && h('li', null, `… ${changes.length - 200} more`),
          ),
        ),
    );
    return section;
  }

  artifactLinks(n, names, viewer) {
    const labels = {
      coarse_plan: 'coarse plan (JSON)',
      'domain.pddl': 'domain, standard PDDL 2.1',
      'domain.extended.pddl': 'domain, extended (:processes)',
      'problem.pddl': 'problem, standard PDDL 2.1',
      'problem.extended.pddl': 'problem, extended',
      planner_output: 'planner output (JSON)',
      fine_plan: 'fine plan (JSON)',
      report: 'consistency report (JSON)',
    };
    const path = (name) =>
      name.endsWith('.extended.pddl') ? `${this.base}/iterations/${n}/${name.replace('.extended', '')}?form=extended` : `${this.base}/iterations/${n}/${name}`;
    const show = async (name) => {
      const url = path(name);
      viewer.hidden = false;
      const pre = h('pre', { tabindex: '0', 'aria-label': name }, 'loading…');
      fill(
        viewer,
        h(
          'div',
          { class: 'inline' },
          h('strong', null, `${name} — ${labels[name] ?? ''}`),
          h('button', { type: 'button', onclick: () => download(url, `iteration-${n}-${name}${name.includes('.') ? '' : '.json'}`).catch((err) => showProblem(viewer, err)) }, 'Download'),
          h('button', { type: 'button', onclick: () => { viewer.hidden = true; } }, 'Close'),
        ),
        pre,
      );
      try {
        const text = await getText(url);
        fill(pre, name.endsWith('.pddl') ? text : JSON.stringify(JSON.parse(text), null, 2));
      } catch (err) {
        showProblem(viewer, err);
      }
      pre.focus();
    };
    return h(
      'nav',
      { 'aria-label': `Artifacts of iteration ${n}`, class: 'artifacts' },
      h('span', null, 'Artifacts: '),
      h(
        'ul',
        { class: 'inline plain' },
        names.map((name) =>
          h(
            'li',
            null,
            h('a', { href: path(name), title: labels[name] ?? name, onclick: (e) => { e.preventDefault(); show(name); } }, name),
          ),
        ),
      ),
    );
  }

  reportView(report) {
    if (!report) return h('p', { class: 'hint' }, 'No consistency report yet.');
    const items = report.items ?? [];
    return h(
      'section',
      { class: 'report', 'data-testid': 'consistency-report', 'aria-labelledby': 'report-h' },
      h('h5', { id: 'report-h' }, 'Consistency report (fine versus coarse)'),
      h(
        'p',
        { class: report.consistent ? 'ok' : 'inconsistent', id: 'report-verdict' },
        report.consistent
          ? 'Consistent: the fine plan agrees with the coarse plan within the tolerances.'
          : [
              `Inconsistent: ${items.length} difference${items.length === 1 ? '' : 's'} beyond tolerance; `,
              report.fixable ? 'fixable by recomputing in another iteration.' : 'not fixable automatically.',
            ],
      ),
      items.length > 0 &&
        h(
          'table',
          { class: 'report-items' },
          h('caption', null, 'Inconsistencies (choose a behavior to highlight it on the timeline)'),
          h(
            'thead',
            null,
            h('tr', null, ['Behavior', 'Field', 'Coarse', 'Fine', 'Delta', 'Tolerance', 'Severity', 'Message', 'Suggestion'].map((t) => h('th', { scope: 'col' }, t))),
          ),
          h(
            'tbody',
            null,
            items.map((i) =>
              h(
                'tr',
                { class: 'inconsistent', 'data-testid': 'report-finding', dataset: { behavior: i.behavior_id ?? '' } },
                h(
                  'td',
                  null,
                  h('button', { type: 'button', class: 'linkish', 'aria-label': `Show ${i.behavior_id} on the timeline`, onclick: () => this.showOnTimeline(i.behavior_id) }, i.behavior_id ?? ''),
                  ' ',
                  i.behavior ?? '',
                ),
                h('td', null, i.field ?? ''),
                h('td', { class: 'n' }, typeof i.coarse === 'number' ? num(i.coarse, 3) : valueText(i.coarse)),
                h('td', { class: 'n' }, typeof i.fine === 'number' ? num(i.fine, 3) : valueText(i.fine)),
                h('td', { class: 'n' }, typeof i.delta === 'number' ? num(i.delta, 3) : valueText(i.delta ?? '')),
                h('td', { class: 'n' }, typeof i.tolerance === 'number' ? num(i.tolerance, 3) : valueText(i.tolerance ?? '')),
                h('td', null, i.severity ?? ''),
                h('td', null, i.message ?? ''),
                h('td', null, i.suggestion ?? ''),
              ),
            ),
          ),
        ),
    );
  }

  finePlanView(fine, origin, flagged) {
    if (!fine) return h('p', { class: 'hint' }, 'No fine plan in this iteration.');
    const rows = (fine.behaviors ?? []).map((fb, i) => {
      const p = fb.planned;
      const bad = flagged.has(p.id);
      return h(
        'tr',
        { class: bad ? 'inconsistent' : null, dataset: { behavior: p.id } },
        h('td', { class: 'n' }, String(i + 1)),
        h('td', null, p.behavior, ' ', h('code', null, p.id), fb.instance?.inserted && ' (inserted)', bad && h('span', { class: 'flag' }, ' — inconsistent, see the report')),
        h('td', null, h('time', null, isoAt(origin, p.start))),
        h('td', null, h('time', null, isoAt(origin, p.start + p.duration))),
        h('td', { class: 'n' }, `${num(p.energy_start)} → ${num(p.energy_end)}`),
        h('td', null, p.note ?? ''),
      );
    });
    return h(
      'table',
      { class: 'fine-plan', id: 'fine-plan-table', tabindex: '-1' },
      h('caption', null, `Fine plan (the timeline as a table) — makespan ${num(fine.makespan, 3)} s, plan ${fine.validated ? 'validated' : 'NOT validated'}`),
      h('thead', null, h('tr', null, ['#', 'Action', 'Start (UTC)', 'End (UTC)', 'Energy (%)', 'Note'].map((t) => h('th', { scope: 'col' }, t)))),
      h('tbody', null, rows),
    );
  }

  plannerView(out) {
    return h(
      'details',
      { class: 'planner-output' },
      h('summary', null, `Planner output — makespan ${num(out.makespan, 3)} s, ${out.validated ? 'validated' : 'not validated'}`),
      h('pre', { tabindex: '0' }, out.plan ?? JSON.stringify(out, null, 2)),
    );
  }

  coarsePlanView(coarse, origin) {
    return h(
      'details',
      { class: 'coarse-plan' },
      h('summary', null, `Coarse plan (stage 4): ${(coarse.behaviors ?? []).length} behaviors with suggested durations`),
      h(
        'table',
        null,
        h('thead', null, h('tr', null, ['#', 'Behavior', 'Start (UTC)', 'Duration (s)', 'Energy (%)', 'Note'].map((t) => h('th', { scope: 'col' }, t)))),
        h(
          'tbody',
          null,
          (coarse.behaviors ?? []).map((b, i) =>
            h(
              'tr',
              null,
              h('td', { class: 'n' }, String(i + 1)),
              h('td', null, b.behavior, ' ', h('code', null, b.id)),
              h('td', null, h('time', null, isoAt(origin, b.start))),
              h('td', { class: 'n' }, num(b.duration, 3)),
              h('td', { class: 'n' }, `${num(b.energy_start)} → ${num(b.energy_end)}`),
              h('td', null, b.note ?? ''),
            ),
          ),
        ),
      ),
    );
  }

  // --- The accepted command sequence -------------------------------------------------------

  async loadCommands() {
    const revision = this.session?.revision;
    this.commandsRevision = revision;
    const csv = `${this.base}/commands.csv`;
    let seq;
    try {
      seq = await api('GET', `${this.base}/commands`);
    } catch (err) {
      this.commandsRevision = undefined;
      showProblem(this.el.commands, err);
      return;
    }
    if (this.commandsRevision !== revision) return; // a newer load is under way
    fill(
      this.el.commands,
      this.signoffBox(seq),
      h(
        'p',
        null,
        `${seq.commands.length} time-tagged commands. `,
        h(
          'a',
          {
            href: csv,
            id: 'commands-csv',
            onclick: (e) => {
              e.preventDefault();
              download(csv, `commands-${this.id}.csv`).catch((err) => showProblem(this.el.commands, err));
            },
          },
          'Download commands.csv',
        ),
      ),
      h(
        'table',
        { class: 'command-table' },
        h('caption', null, 'Commands in time order'),
        h('thead', null, h('tr', null, ['Seq', 'Start (UTC)', 'End (UTC)', 'Behavior', 'Instruction', 'Parameters'].map((t) => h('th', { scope: 'col' }, t)))),
        h(
          'tbody',
          null,
          seq.commands.map((c) =>
            h(
              'tr',
              null,
              h('td', { class: 'n' }, String(c.seq)),
              h('td', null, time(c.start)),
              h('td', null, time(c.end)),
              h('td', null, h('code', null, c.behavior_id), ' ', c.behavior ?? ''),
              h('td', null, c.name),
              h('td', null, h('code', { class: 'params' }, JSON.stringify(c.params))),
            ),
          ),
        ),
      ),
    );
  }

  /** The sign-off state of the served sequence, and the action when it is unsigned. */
  signoffBox(seq) {
    const earlier = (this.session?.state?.signoffs ?? []).filter((so) => so.sha256 !== seq.sha256 || so.iteration !== seq.iteration);
    const error = h('div', { class: 'action-error', 'aria-live': 'assertive' });
    const name = h('input', { id: 'signoff-by', type: 'text', autocomplete: 'name', maxlength: '200', required: true });
    const form =
      !seq.signed &&
      h(
        'form',
        {
          class: 'inline',
          onsubmit: async (e) => {
            e.preventDefault();
            await this.signOff(name.value, error);
          },
        },
        h('label', { for: 'signoff-by' }, 'Flight director'),
        name,
        h('button', { type: 'submit', id: 'signoff-button' }, 'Sign off for uplink'),
      );
    return h(
      'div',
      { id: 'signoff', class: `signoff ${seq.signed ? 'signed' : 'unsigned'}`, role: 'status' },
      h(
        'p',
        { class: 'signoff-state' },
        h('strong', null, seq.signed ? `Signed off for uplink by ${seq.signed_by}` : 'Not signed off for uplink'),
        seq.signed ? [' at ', time(seq.signed_at)] : ': no flight director has signed this command sequence.',
      ),
      h('p', null, `Iteration ${seq.iteration}, SHA-256 of commands.csv `, h('code', { id: 'plan-sha256' }, seq.sha256)),
      earlier.length > 0 &&
        h(
          'p',
          { class: 'hint' },
          `Earlier sign-offs (${earlier.length}) are of other plans and do not cover this one: `,
          earlier.map((so, i) => [i > 0 ? '; ' : '', `iteration ${so.iteration} by ${so.by} (`, h('code', null, so.sha256.slice(0, 12)), ')']),
        ),
      form,
      error,
    );
  }

  /** Signs the sequence on screen off at the session's revision; a 409 is shown and the view refreshed. */
  async signOff(by, error) {
    const revision = this.session.revision;
    showProblem(error, null);
    try {
      const r = await api('POST', `${this.base}/signoff`, { revision, by });
      fill(this.el.note, `Signed off by ${r.by} at revision ${r.revision}: SHA-256 ${r.sha256}.`);
    } catch (err) {
      const extra =
        err.code === 'stale_revision'
          ? `The sign-off was based on revision ${revision}, but the session is at revision ${err.details?.current ?? '?'}: check the commands shown now and sign again.`
          : null;
      showProblem(error, err, extra);
    }
    await this.refresh();
  }

  /** The latest telemetry reconciliation, if the rover has reported. */
  reconciliationBox() {
    const recs = this.session?.state?.reconciliations ?? [];
    const r = recs[recs.length - 1];
    if (!r) return null;
    const shown = (v) => (v === null || v === undefined ? 'not reported' : typeof v === 'object' ? JSON.stringify(v) : String(v));
    return h(
      'div',
      { id: 'reconciliation', class: 'reconciliation' },
      h(
        'p',
        null,
        h('strong', null, `Telemetry at `),
        time(r.at),
        ` (done: ${r.completed.length > 0 ? r.completed.join(', ') : 'nothing'}), against iteration ${r.iteration}: `,
        r.replanned ? `beyond tolerance, planned again from the report (iteration ${r.new_iteration} on).` : 'within tolerance, the plan stands.',
      ),
      h(
        'table',
        { class: 'findings-table' },
        h('caption', null, 'Predicted versus reported'),
        h('thead', null, h('tr', null, ['Item', 'Field', 'Predicted', 'Reported', 'Delta', 'Tolerance', ''].map((t) => h('th', { scope: 'col' }, t)))),
        h(
          'tbody',
          null,
          r.findings.map((f) =>
            h(
              'tr',
              { class: f.beyond_tolerance ? 'beyond' : null },
              h('td', null, f.item),
              h('td', null, f.field),
              h('td', null, shown(f.predicted)),
              h('td', null, shown(f.actual)),
              h('td', { class: 'n' }, num(f.delta, 3)),
              h('td', { class: 'n' }, String(f.tolerance)),
              h('td', null, f.beyond_tolerance ? 'beyond tolerance' : 'within'),
            ),
          ),
        ),
      ),
    );
  }
}

/** A time as `2019-12-30 20:33:46` (UTC) in a `<time>` with the full ISO value. */
function shortTime(iso) {
  return h('time', { datetime: iso, title: iso }, iso.replace('T', ' ').replace(/\.\d+Z$/, ''));
}

/** Differences smaller than these are not changes: half a second, a hundredth of a percent. */
export const DIFF_MS = 500;
export const DIFF_ENERGY = 0.01;

/**
 * What changed from timeline `a` to timeline `b` (with their reports `ra`, `rb`), by behavior
 * id: `added`, `removed`, `changed` (the fine plan's start, duration or energy), `coarse` (only
 * the coarse plan's span: a fed-back iteration), `same`; in `b`'s order, then `a`'s removed
 * ones. Also the findings gone and new.
 */
export function diffOf(a, b, ra, rb) {
  const ms = Date.parse;
  const before = new Map(a.behaviors.map((x) => [x.id, x]));
  const after = new Set(b.behaviors.map((x) => x.id));
  const rows = [];
  const span = (x) => ms(x.end) - ms(x.start);
  for (const y of b.behaviors) {
    const x = before.get(y.id);
    const durB = span(y);
    if (!x) {
      rows.push({ id: y.id, kind: 'added', a: null, b: y, durB });
      continue;
    }
    const durA = span(x);
    const dStart = ms(y.start) - ms(x.start);
    const dEnergy = y.energy_end - x.energy_end;
    const fine = Math.abs(dStart) >= DIFF_MS || Math.abs(durB - durA) >= DIFF_MS || Math.abs(dEnergy) >= DIFF_ENERGY || Math.abs(y.energy_start - x.energy_start) >= DIFF_ENERGY;
    let coarse = null;
    if (x.coarse && y.coarse) {
      const c = { dStart: ms(y.coarse.start) - ms(x.coarse.start), dDuration: span(y.coarse) - span(x.coarse) };
      if (Math.abs(c.dStart) >= DIFF_MS || Math.abs(c.dDuration) >= DIFF_MS) coarse = c;
    } else if (x.coarse || y.coarse) {
      coarse = { dStart: 0, dDuration: 0, note: x.coarse ? 'left the coarse plan' : 'entered the coarse plan' };
    }
    rows.push({ id: y.id, kind: fine ? 'changed' : coarse ? 'coarse' : 'same', a: x, b: y, durA, durB, dStart, dEnergy, coarse });
  }
  for (const x of a.behaviors) {
    if (!after.has(x.id)) rows.push({ id: x.id, kind: 'removed', a: x, b: null, durA: span(x) });
  }
  const extent = (t) => (t.behaviors.length ? Math.max(...t.behaviors.map((x) => ms(x.end))) - Math.min(...t.behaviors.map((x) => ms(x.start))) : 0);
  const makespan = `${duration(extent(a))} → ${duration(extent(b))} (${shift(extent(b) - extent(a))})`;
  const key = (f) => `${f.behavior_id}/${f.field}/${f.instruction ?? ''}/${f.instruction_index ?? ''}`;
  const fa = ra?.items ?? [];
  const fb = rb?.items ?? [];
  const ka = new Set(fa.map(key));
  const kb = new Set(fb.map(key));
  return {
    rows,
    makespan,
    reports: [ra ?? null, rb ?? null],
    resolved: fa.filter((f) => !kb.has(key(f))),
    found: fb.filter((f) => !ka.has(key(f))),
  };
}
