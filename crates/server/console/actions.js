// The operator's actions: the panel of the stage (stage 1 and 2 edits, revision or
// acceptance, cancel), shown only with the actions the session's `waiting_for.actions`
// lists, and sending one with the revision on screen.

import { api } from './api.js';
import { fill, h, showProblem } from './dom.js';
import { behaviorsPanel } from './behaviors.js';
import { compareSection } from './compare.js';
import { operationsPanel } from './operations.js';
import { stageName } from './stages.js';

/** Sends `event` with the revision on screen; a 409 is shown and the view refreshed. */
export async function act(view, event, what) {
  if (view.busy) return;
  const revision = view.session.revision;
  view.focusKey = document.activeElement?.dataset?.key ?? null;
  view.busy = true;
  view.el.panel.disabled = true;
  view.el.panel.setAttribute('aria-busy', 'true');
  showProblem(view.el.error, null);
  fill(view.el.note);
  try {
    const s = await api('POST', `${view.base}/actions`, { revision, event });
    fill(view.el.note, `${what}: applied at revision ${revision}; the session is at revision ${s.revision}.`);
    view.setSession(s);
  } catch (err) {
    const extra =
      err.code === 'stale_revision'
        ? `Your action was based on revision ${revision}, but the session is at revision ` +
          `${err.details?.current ?? '?'}: someone (or a worker) changed it first. Nothing was applied. ` +
          'The view now shows the current session: check it and act again.'
        : null;
    showProblem(view.el.error, err, extra);
    view.el.error.scrollIntoView({ block: 'nearest' });
    await view.refresh();
  } finally {
    view.busy = false;
    view.el.panel.disabled = false;
    view.el.panel.removeAttribute('aria-busy');
    restoreFocus(view);
  }
}

/** After an action, focus the same control again, or else the panel (keyboard users). */
function restoreFocus(view) {
  if (!view.focusKey) return;
  const el = view.el.panel.querySelector(`[data-key="${CSS.escape(view.focusKey)}"]`);
  view.focusKey = null;
  if (el && !el.disabled) el.focus();
  else view.el.panel.focus({ preventScroll: true });
}

/** The operator's panel: what the stage shows and the actions `waiting_for` allows. */
export function renderPanel(view, s) {
  const actions = s.waiting_for?.actions ?? [];
  const can = (a) => actions.includes(a);
  let body;
  if (s.status === 'running') body = runningPanel(s);
  else if (s.stage === 'operation_planning') body = operationsPanel(view, s, can);
  else if (s.stage === 'coarse_behaviors') body = behaviorsPanel(view, s, can);
  else if (s.stage === 'awaiting_revision') body = revisionPanel(view, s, can);
  else body = finishedPanel(s);
  fill(
    view.el.panel,
    h('legend', null, `Operator actions — ${stageName(s.stage)}`),
    body,
    compareSection(view, s),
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
              if (confirm('Cancel this session? A cancelled session cannot go on.')) view.act({ type: 'cancel' }, 'Cancel');
            },
          },
          'Cancel session',
        ),
      ),
  );
}

/** A stage running in a worker: nothing to do but wait (or cancel). */
function runningPanel(s) {
  return h(
    'p',
    null,
    `${stageName(s.stage)} runs in a worker; the view follows it. `,
    'Stages 3 to 7 run by themselves; the session waits for you again at stage 2 edits, for revision, or when it is accepted.',
  );
}

// After stage 5, 6 or 7: the operator revises the top-level plan, or accepts the fine plan.
function revisionPanel(view, s, can) {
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
            onclick: () => view.act({ type: 'accept' }, 'Accept'),
          },
          'Accept the fine plan',
        ),
      can('revise') &&
        h('button', { type: 'button', dataset: { key: 'revise-1' }, onclick: () => view.act({ type: 'revise', to: 'operation_planning' }, 'Revise from stage 1') }, 'Revise from stage 1 (operations)'),
      can('revise') &&
        h(
          'button',
          { type: 'button', disabled: !s.state?.behaviors, dataset: { key: 'revise-2' }, onclick: () => view.act({ type: 'revise', to: 'coarse_behaviors' }, 'Revise from stage 2') },
          'Revise from stage 2 (behaviors)',
        ),
    ),
    can('accept') && !hasFine && h('p', { id: 'accept-why', class: 'hint' }, 'There is no fine plan to accept: revise the plan.'),
  ];
}

/** A session that takes no action here: accepted, failed or cancelled. */
function finishedPanel(s) {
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
