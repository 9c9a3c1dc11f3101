// The consistency report of an iteration (fine versus coarse): the verdict and a row per
// finding, each able to show its behavior on the timeline.

import { h, num, valueText } from './dom.js';

/** The consistency report of an iteration; `show(id)` shows a behavior on the timeline. */
export function reportView(report, show) {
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
                h('button', { type: 'button', class: 'linkish', 'aria-label': `Show ${i.behavior_id} on the timeline`, onclick: () => show(i.behavior_id) }, i.behavior_id ?? ''),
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
