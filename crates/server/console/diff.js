// What changed between two iterations: `diffOf` compares their timelines and reports by
// behavior, `diffView` draws the pickers, the summary, the table and the server's causes.

import { h, num, select, showProblem } from './dom.js';
import { duration, shift } from './timeline.js';

/**
 * The diff section of iteration `n` against iteration `from` (of the iteration `numbers`):
 * the two pickers, the summary, findings gone and new, the table of behaviors that differ
 * and the server's causes. `on.from(k)` and `on.to(k)` pick the iterations, `on.show(id)`
 * shows a behavior on the timeline.
 */
export function diffView(numbers, n, from, diff, before, causes, on) {
  const section = h('section', { class: 'iteration-diff', 'data-testid': 'iteration-diff', 'aria-labelledby': 'diff-h' }, h('h5', { id: 'diff-h' }, 'What changed between iterations'));
  if (numbers.length < 2) {
    section.append(h('p', { class: 'hint' }, 'Only one iteration so far: nothing to compare.'));
    return section;
  }
  const pick = select(
    { id: 'diff-from', onchange: (e) => on.from(Number(e.target.value)) },
    numbers.filter((k) => k !== n).map((k) => [String(k), `Iteration ${k}`]),
    String(from),
  );
  const to = select(
    {
      id: 'diff-to',
      onchange: (e) => on.to(Number(e.target.value)),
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
                  : h('button', { type: 'button', class: 'linkish', 'aria-label': `Show ${r.id} on the timeline`, onclick: () => on.show(r.id) }, r.id),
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
