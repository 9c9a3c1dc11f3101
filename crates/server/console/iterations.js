// The iterations of stages 5–7: the buttons that choose one, and the chosen one drawn (its
// artifacts, the plan in time with its margins and the site map, the report, the diff with
// another iteration, the fine plan, the planner output and the coarse plan).

import { api } from './api.js';
import { fill, h, isoAt, num, showProblem, time } from './dom.js';
import { artifactLinks } from './artifacts.js';
import { diffOf, diffView } from './diff.js';
import { createMap } from './map.js';
import { loadMargins } from './margins.js';
import { reportView } from './report.js';
import { createTimeline } from './timeline.js';

/** Reads the session's iterations, keeps the selection (else the newest) and draws it. */
export async function loadIterations(view) {
  // Answers may come back out of order (two events in quick succession): only the latest
  // call's answer is shown, or an older list, without the newest iteration, would choose
  // an older one.
  const call = (view.iterationsCall = (view.iterationsCall ?? 0) + 1);
  let list;
  try {
    list = await api('GET', `${view.base}/iterations`);
  } catch (err) {
    if (call === view.iterationsCall) {
      view.drawnKey = null;
      showProblem(view.el.iterDetail, err);
    }
    return;
  }
  if (call !== view.iterationsCall) return;
  view.iterations = list.items;
  const numbers = view.iterations.map((i) => i.number);
  if (!numbers.includes(view.selected)) view.selected = numbers[numbers.length - 1] ?? null;
  renderIterList(view);
  if (view.selected !== null) loadIteration(view, view.selected);
  else {
    view.drawnKey = null;
    fill(view.el.iterDetail, h('p', { class: 'hint' }, 'No iteration yet: the first starts at stage 5.'));
  }
}

/** The buttons that choose the iteration shown. */
function renderIterList(view) {
  fill(
    view.el.iterList,
    view.iterations.length > 0 &&
      h(
        'div',
        { class: 'inline', role: 'group', 'aria-label': 'Choose an iteration' },
        view.iterations.map((it) =>
          h(
            'button',
            {
              type: 'button',
              'aria-pressed': String(it.number === view.selected),
              onclick: () => {
                view.selected = it.number;
                renderIterList(view);
                loadIteration(view, it.number);
              },
            },
            `Iteration ${it.number}`,
          ),
        ),
      ),
  );
}

/** Reads iteration `n` (and the one it is compared with) and draws it, unless already drawn. */
async function loadIteration(view, n) {
  const numbers = view.iterations.map((i) => i.number);
  // The iteration to compare with: the operator's choice, else the one before.
  let from = numbers.includes(view.diffFrom) && view.diffFrom !== n ? view.diffFrom : null;
  if (from === null) from = numbers.filter((k) => k < n).pop() ?? numbers.find((k) => k !== n) ?? null;
  // Nothing new (an event replayed, a refresh): keep what is shown, with its zoom and focus.
  const summaryOf = (k) => view.iterations.find((i) => i.number === k);
  const key = `${n}/${summaryOf(n)?.updated_at}/${from}/${summaryOf(from)?.updated_at}`;
  // Only the latest call draws, and a call for what is already drawn draws nothing and
  // stops any call still on its way: replayed report events switch the selection back and
  // forth, and each drawing replaces the view under the operator's zoom and focus.
  if (key === view.drawnKey && view.el.iterDetail.isConnected) {
    view.iterationCall = (view.iterationCall ?? 0) + 1;
    view.pendingKey = null;
    return;
  }
  if (key === view.pendingKey) return;
  view.pendingKey = key;
  const call = (view.iterationCall = (view.iterationCall ?? 0) + 1);
  const timelineOf = (k) =>
    api('GET', `${view.base}/iterations/${k}/timeline`).catch((err) => ({ error: err }));
  let it;
  let tl;
  let before;
  let beforeReport;
  let causes;
  try {
    [it, tl, before, beforeReport, causes] = await Promise.all([
      api('GET', `${view.base}/iterations/${n}`),
      timelineOf(n),
      from === null ? null : timelineOf(from),
      from === null ? null : api('GET', `${view.base}/iterations/${from}/report`).catch(() => null),
      // The server's diff, with a cause for every change (only against an earlier iteration).
      from === null || from >= n ? null : api('GET', `${view.base}/iterations/${n}/diff?against=${from}`).catch(() => null),
    ]);
  } catch (err) {
    if (call !== view.iterationCall) return;
    view.pendingKey = null;
    view.drawnKey = null;
    showProblem(view.el.iterDetail, err);
    return;
  }
  if (call !== view.iterationCall) return;
  view.pendingKey = null;
  if (n !== view.selected || view.closed) return;
  view.drawnKey = key;
  const keepFocus = view.el.iterDetail.contains(document.activeElement) ? document.activeElement.id : null;
  // A new drawing of the same iteration keeps the operator's range, opened bars and focus
  // (taken before the old view leaves the page, with the focus on it).
  const kept = view.timeline && view.timelineOf === n ? view.timeline.keep() : null;
  const summary = view.iterations.find((i) => i.number === n);
  const origin = view.job?.scenario?.start;
  const flagged = new Set((it.report?.items ?? []).map((i) => i.behavior_id));
  const viewer = h('div', { class: 'viewer', hidden: true });
  const tlRoot = h('div', { class: 'tl-root' });
  const marginsRoot = h('p', { class: 'margins', 'data-testid': 'margins' });
  const mapRoot = h('div', { class: 'map-root' });
  // The behaviors a finding or the session's infeasibility names: their paths are highlighted.
  const named = new Set(flagged);
  if (n === view.session?.iteration) for (const r of view.session?.state?.infeasibility?.reasons ?? []) for (const b of r.behaviors ?? []) named.add(b);
  const risk = new Map();
  const diff = before && !before.error && tl && !tl.error ? diffOf(before, tl, beforeReport, it.report) : null;
  const show = (id) => showOnTimeline(view, id);
  const pickers = {
    from: (k) => {
      view.diffFrom = k;
      loadIteration(view, view.selected);
    },
    to: (k) => {
      view.diffFrom = from;
      view.selected = k;
      renderIterList(view);
      loadIteration(view, view.selected);
    },
    show,
  };
  const marks = new Map();
  for (const r of diff?.rows ?? []) if (r.kind !== 'same' && r.kind !== 'removed') marks.set(r.id, `diff-${r.kind}`);
  fill(
    view.el.iterDetail,
    h('h4', { id: 'iteration-h' }, `Iteration ${n}`),
    h('p', { class: 'hint' }, 'Created ', time(it.created_at), ', last written ', time(it.updated_at), '.'),
    artifactLinks(view.base, n, summary?.artifacts ?? [], viewer),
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
      mapRoot,
    ),
    reportView(it.report, show),
    diffView(view.iterations.map((i) => i.number), n, from, diff, before, causes, pickers),
    finePlanView(it.fine_plan, origin, flagged),
    it.planner_output && plannerView(it.planner_output),
    it.coarse_plan && coarsePlanView(it.coarse_plan, origin),
  );
  if (tl?.error) {
    showProblem(tlRoot, tl.error);
  } else if (tl) {
    view.map = createMap(mapRoot, view.job?.scenario, tl, named);
    const map = view.map;
    view.timeline = createTimeline(tlRoot, tl, {
      compare: diff ? { data: before, label: `Iteration ${from}` } : null,
      marks,
      onSelect: (id) => markBehavior(view, id),
      onHover: (id) => map?.hover(id),
      classOf: (id) => risk.get(id),
    });
    view.timelineOf = n;
    if (kept) view.timeline.restore(kept);
    const tlc = view.timeline;
    if (view.session?.stage === 'accepted' && it.fine_plan) loadMargins(marginsRoot, view.base, n, risk, () => tlc.redraw());
    else marginsRoot.hidden = true;
  }
  if (keepFocus && document.getElementById(keepFocus)) document.getElementById(keepFocus).focus();
}

/** Marks behavior `id` in the report, the diff and the fine plan table (chosen on the timeline). */
function markBehavior(view, id) {
  for (const el of view.el.iterDetail.querySelectorAll('tr.selected')) el.classList.remove('selected');
  for (const el of view.el.iterDetail.querySelectorAll(`tr[data-behavior="${CSS.escape(id)}"]`)) el.classList.add('selected');
}

/** Highlights behavior `id` on the timeline (a finding or a diff row chosen). */
function showOnTimeline(view, id) {
  markBehavior(view, id);
  view.timeline?.select(id);
  view.map?.highlight(id);
  view.timeline?.svg.scrollIntoView({ block: 'nearest' });
}

function finePlanView(fine, origin, flagged) {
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

function plannerView(out) {
  return h(
    'details',
    { class: 'planner-output' },
    h('summary', null, `Planner output — makespan ${num(out.makespan, 3)} s, ${out.validated ? 'validated' : 'not validated'}`),
    h('pre', { tabindex: '0' }, out.plan ?? JSON.stringify(out, null, 2)),
  );
}

function coarsePlanView(coarse, origin) {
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
