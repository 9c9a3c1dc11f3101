// Comparing every option (issue 13): at stage 1 or awaiting revision, "Compare options"
// asks `POST /api/v1/sessions/{id}/compare` with the revision on screen and shows one row per
// (operation, option); "Choose" on a row sends `choose_option` with that revision (from
// awaiting revision it first goes back to stage 1 with `revise`).

import { api } from './api.js';
import { h, num, showProblem } from './dom.js';

function hms(s) {
  if (s === null || s === undefined) return '—';
  const t = Math.max(0, Math.round(s));
  const pad = (x) => String(x).padStart(2, '0');
  return `${Math.floor(t / 3600)}h${pad(Math.floor(t / 60) % 60)}m${pad(t % 60)}s`;
}

const pct = (x) => (x === null || x === undefined ? '—' : `${num(x)} %`);

/** Asks for a comparison at the revision on screen and keeps it on the view. */
async function runCompare(view, error) {
  if (view.busy) return;
  const revision = view.session.revision;
  view.busy = true;
  view.el.panel.disabled = true;
  view.el.panel.setAttribute('aria-busy', 'true');
  showProblem(error, null);
  try {
    view.comparison = await api('POST', `${view.base}/compare`, { revision });
  } catch (err) {
    view.comparisonError = err;
  } finally {
    view.busy = false;
    view.el.panel.disabled = false;
    view.el.panel.removeAttribute('aria-busy');
  }
  view.renderPanel(view.session);
}

/** Picks a row: `choose_option` (0-based operation) with the shown revision. */
async function choose(view, row) {
  const what = `Option ${row.option} of operation ${row.operation} (from the comparison)`;
  const actions = view.session.waiting_for?.actions ?? [];
  if (!actions.includes('choose_option')) {
    // Awaiting revision: back to stage 1 first, where options are chosen.
    if (!actions.includes('revise')) return;
    await view.act({ type: 'revise', to: 'operation_planning' }, 'Revise from stage 1');
    if (!(view.session.waiting_for?.actions ?? []).includes('choose_option')) return;
  }
  await view.act({ type: 'choose_option', operation: row.operation - 1, option: row.option }, what);
}

/**
 * The "Compare options" section of the panel, or null where it does not apply: where the
 * session allows choosing an option, or revising back to stage 1 to choose one.
 */
export function compareSection(view, s) {
  const actions = s.waiting_for?.actions ?? [];
  if (!actions.includes('choose_option') && !actions.includes('revise')) return null;
  const error = h('div', { class: 'action-error', 'aria-live': 'assertive' });
  if (view.comparisonError) {
    showProblem(error, view.comparisonError);
    view.comparisonError = null;
  }
  const c = view.comparison;
  const fresh = c && c.revision === s.revision;
  const table =
    c &&
    h(
      'table',
      { 'data-testid': 'compare-table', class: 'compare-table' },
      h('caption', null, `Every option, compared at revision ${c.revision}`, fresh ? '' : ' (the session has changed since: compare again)'),
      h(
        'thead',
        null,
        h(
          'tr',
          null,
          ['#', 'operation', 'option', '', 'outcome', 'makespan', 'min energy', 'final energy', 'link', 'iterations', 'why not accepted', ''].map((t) => h('th', null, t)),
        ),
      ),
      h(
        'tbody',
        null,
        c.rows.map((r) =>
          h(
            'tr',
            { class: [r.current ? 'current' : '', r.best ? 'best' : ''].join(' ').trim() || null, dataset: { operation: String(r.operation), option: r.option } },
            h('td', null, String(r.operation)),
            h('td', null, r.name),
            h('td', null, r.option),
            h('td', null, [r.current ? 'current' : '', r.best ? 'best' : ''].filter(Boolean).join(', ')),
            h('td', null, r.outcome),
            h('td', null, hms(r.makespan_s)),
            h('td', null, pct(r.min_energy)),
            h('td', null, pct(r.final_energy)),
            h('td', null, hms(r.link_s)),
            h('td', null, String(r.iterations)),
            h('td', null, r.explanation ?? ''),
            h(
              'td',
              null,
              !r.current &&
                h(
                  'button',
                  {
                    type: 'button',
                    disabled: !fresh,
                    dataset: { key: `compare-choose-${r.operation}-${r.option}` },
                    'aria-label': `Choose option ${r.option} for operation ${r.operation}`,
                    onclick: () => choose(view, r),
                  },
                  'Choose',
                ),
            ),
          ),
        ),
      ),
    );
  return h(
    'section',
    { class: 'compare' },
    h('h3', null, 'Compare options'),
    h(
      'p',
      null,
      'Runs the whole loop once per option of every operation that has more than one, the others as they are. ',
      h('button', { type: 'button', dataset: { key: 'compare' }, onclick: () => runCompare(view, error) }, c ? 'Compare again' : 'Compare options'),
    ),
    error,
    table,
  );
}
