// The plan in time: a timeline (SVG) of one iteration's fine plan — communication windows
// shaded, a bar per behavior (inserted ones hatched, expandable to their virtual
// instructions), the coarse plan as a thinner lane, optionally another iteration as a lane to
// compare with — and under it the battery charge on the same UTC axis with the floor and each
// behavior's threshold (a breach in red). Zoom and pan with the wheel, by dragging, with the
// buttons or the keyboard. The data is `GET …/iterations/{n}/timeline` as the API gives it.

const NS = 'http://www.w3.org/2000/svg';
const SEC = 1000;
const MIN = 60 * SEC;
const HOUR = 60 * MIN;
const DAY = 24 * HOUR;
const STEPS = [
  SEC, 2 * SEC, 5 * SEC, 10 * SEC, 15 * SEC, 30 * SEC,
  MIN, 2 * MIN, 5 * MIN, 10 * MIN, 15 * MIN, 30 * MIN,
  HOUR, 2 * HOUR, 3 * HOUR, 6 * HOUR, 12 * HOUR,
  DAY, 2 * DAY, 7 * DAY, 14 * DAY, 30 * DAY, 90 * DAY, 365 * DAY,
];
const GUTTER = 118; // lane labels
const RIGHT = 16;
const AXIS = 40;
const ROW = 26;
const INSTR_ROW = 18;
const THIN = 12;
const ENERGY_H = 170;
let clipIds = 0;

/** An SVG element with attributes (null and undefined are skipped) and children. */
function s(tag, attrs, ...children) {
  const el = document.createElementNS(NS, tag);
  if (attrs) {
    for (const k in attrs) {
      const v = attrs[k];
      if (v !== null && v !== undefined && v !== false) el.setAttribute(k, v === true ? '' : String(v));
    }
  }
  for (const c of children) if (c !== null && c !== undefined && c !== false) el.append(c);
  return el;
}

const pad2 = (n) => String(n).padStart(2, '0');

/** A duration for people: `1 h 05 min`, `3 min 20 s`, `12.5 s`. */
export function duration(ms) {
  const neg = ms < 0;
  let x = Math.abs(ms) / 1000;
  let out;
  if (x < 60) out = `${Number.isInteger(x) ? x : x.toFixed(1)} s`;
  else if (x < 3600) out = `${Math.floor(x / 60)} min ${pad2(Math.round(x % 60))} s`;
  else if (x < 86400) out = `${Math.floor(x / 3600)} h ${pad2(Math.floor((x % 3600) / 60))} min`;
  else {
    const hours = Math.round(x / 3600);
    out = `${Math.floor(hours / 24)} d ${hours % 24} h`;
  }
  return neg ? `−${out}` : out;
}

/** A signed shift: `+3 min 20 s`, `−12.5 s`, `0 s`. */
export function shift(ms) {
  if (Math.abs(ms) < 1) return '0 s';
  return ms > 0 ? `+${duration(ms)}` : duration(ms);
}

function iso(ms) {
  return new Date(ms).toISOString();
}

/** `2019-12-23 22:31:50` (UTC), shorter than ISO for tooltips and the range. */
function stamp(ms) {
  return iso(ms).replace('T', ' ').replace(/\.000Z$/, '').replace('Z', '');
}

function paramsText(p) {
  const entries = Object.entries(p ?? {});
  if (!entries.length) return 'none';
  return entries.map(([k, v]) => `${k} = ${typeof v === 'string' ? v : JSON.stringify(v)}`).join(', ');
}

/** Packs spans `[a, b]` into rows so that none overlap; returns each one's row. */
function packRows(spans) {
  const order = spans.map((_, i) => i).sort((i, j) => spans[i][0] - spans[j][0]);
  const ends = [];
  const rows = new Array(spans.length);
  for (const i of order) {
    let r = ends.findIndex((e) => e <= spans[i][0]);
    if (r < 0) {
      r = ends.length;
      ends.push(0);
    }
    ends[r] = spans[i][1];
    rows[i] = r;
  }
  return { rows, count: Math.max(1, ends.length) };
}

/** The timeline's data in milliseconds. */
function prepare(t) {
  const ms = (x) => Date.parse(x);
  const behaviors = (t.behaviors ?? []).map((b, i) => ({
    b,
    i,
    id: b.id,
    start: ms(b.start),
    end: ms(b.end),
    coarse: b.coarse ? { start: ms(b.coarse.start), end: ms(b.coarse.end) } : null,
    instructions: (b.instructions ?? []).map((x) => ({ x, start: ms(x.start), end: ms(x.end) })),
  }));
  const windows = (t.windows ?? []).map((w) => ({ w, start: ms(w.start), end: ms(w.end) }));
  const energy = (t.energy ?? []).map((p) => ({ t: ms(p.t), e: p.energy }));
  const thresholds = new Map((t.thresholds ?? []).map((x) => [x.id, x.energy]));
  const packed = packRows(behaviors.map((b) => [b.start, b.end]));
  behaviors.forEach((b, k) => { b.row = packed.rows[k]; });
  return { raw: t, behaviors, windows, energy, thresholds, rows: packed.count, byId: new Map(behaviors.map((b) => [b.id, b])) };
}

function extentOf(d, other) {
  let lo = Infinity;
  let hi = -Infinity;
  const take = (a, b) => {
    if (Number.isFinite(a) && a < lo) lo = a;
    if (Number.isFinite(b) && b > hi) hi = b;
  };
  for (const b of d.behaviors) {
    take(b.start, b.end);
    if (b.coarse) take(b.coarse.start, b.coarse.end);
  }
  if (other) for (const b of other.behaviors) take(b.start, b.end);
  // The plan's span; the windows only when there is no plan (zoom out to see them whole).
  if (!Number.isFinite(lo)) for (const w of d.windows) take(w.start, w.end);
  if (!Number.isFinite(lo)) {
    lo = Date.parse(d.raw.start) || 0;
    hi = lo + HOUR;
  }
  if (hi - lo < MIN) hi = lo + MIN;
  const pad = (hi - lo) * 0.02;
  return [lo - pad, hi + pad];
}

/** UTC ticks for `[t0, t1]` over `width` pixels: `{step, ticks}`. */
export function ticks(t0, t1, width) {
  const want = Math.max(2, Math.floor(width / 95));
  const span = t1 - t0;
  const step = STEPS.find((st) => span / st <= want) ?? STEPS[STEPS.length - 1];
  const out = [];
  for (let t = Math.ceil(t0 / step) * step; t <= t1; t += step) out.push(t);
  return { step, ticks: out };
}

function tickLabel(t, step, prev) {
  const d = new Date(t);
  const date = `${d.getUTCFullYear()}-${pad2(d.getUTCMonth() + 1)}-${pad2(d.getUTCDate())}`;
  const hm = `${pad2(d.getUTCHours())}:${pad2(d.getUTCMinutes())}`;
  const time = step < MIN ? `${hm}:${pad2(d.getUTCSeconds())}` : hm;
  const newDay = prev === null || new Date(prev).getUTCDate() !== d.getUTCDate() || t - prev >= DAY;
  if (step >= DAY) return [date, ''];
  return [time, newDay ? date : ''];
}

/**
 * Draws the timeline and the energy plot of `data` into `root`. `options`: `compare` (another
 * iteration's timeline data and its `label`, drawn as a lane), `marks` (a Map of behavior id
 * to a class: `diff-added`, `diff-changed`), `classOf(id)` (another class for a bar, read at
 * every drawing: the margins' risk), `onSelect(id)` when a bar is chosen, `onHover(id)` when
 * the pointer or the focus comes to a behavior (null: leaves it). Returns a
 * controller: `select(id)`, `setView(t0, t1)`, `keep()` and `restore(kept)`, `redraw()`, `drawMs` (the last drawing's time).
 */
export function createTimeline(root, data, options = {}) {
  const d = prepare(data);
  const other = options.compare ? prepare(options.compare.data) : null;
  const marks = options.marks ?? new Map();
  const full = extentOf(d, other);
  const state = { t0: full[0], t1: full[1], expanded: new Set(), selected: null, focus: null, tip: null };
  const clip = `tl-clip-${++clipIds}`;
  const eclip = `tl-eclip-${++clipIds}`;
  const hatch = `tl-hatch-${++clipIds}`;

  const range = document.createElement('output');
  range.className = 'tl-range';
  range.dataset.testid = 'timeline-range';
  range.setAttribute('aria-live', 'polite');
  const button = (label, title, fn, extra = {}) => {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = label;
    b.title = title;
    // Symbols get a name; a worded button keeps its visible text as its name.
    if (label.length <= 3) b.setAttribute('aria-label', title);
    for (const [k, v] of Object.entries(extra)) b.setAttribute(k, v);
    b.addEventListener('click', fn);
    return b;
  };
  const allBtn = button('Show all instructions', 'Show the virtual instructions of every behavior', () => {
    if (state.expanded.size === d.behaviors.length) state.expanded.clear();
    else for (const b of d.behaviors) state.expanded.add(b.id);
    draw();
  }, { 'aria-pressed': 'false' });
  const toolbar = document.createElement('div');
  toolbar.className = 'tl-toolbar';
  toolbar.setAttribute('role', 'toolbar');
  toolbar.setAttribute('aria-label', 'Timeline zoom and pan');
  toolbar.append(
    button('+', 'Zoom in', () => zoom(0.5)),
    button('−', 'Zoom out', () => zoom(2)),
    button('←', 'Pan earlier', () => pan(-0.25)),
    button('→', 'Pan later', () => pan(0.25)),
    button('Fit', 'Show the whole plan', () => setView(full[0], full[1])),
    allBtn,
    range,
  );

  const svg = s('svg', {
    class: 'timeline',
    'data-testid': 'timeline',
    role: 'group',
    tabindex: '0',
    'aria-roledescription': 'timeline',
    'aria-label':
      `Timeline of ${d.behaviors.length} behaviors and ${d.windows.length} communication windows. ` +
      'Plus and minus zoom, left and right arrows pan, Home shows the whole plan; Tab reaches the bars, ' +
      'arrows move between them, Enter shows a behavior’s instructions. The fine plan table below has the same plan as text.',
  });
  const energySvg = s('svg', {
    class: 'energy-plot',
    'data-testid': 'energy-plot',
    role: 'img',
    'aria-label': `Battery charge over time (percent), floor ${data.floor} %`,
  });
  const tip = document.createElement('div');
  tip.className = 'tl-tip';
  tip.setAttribute('role', 'tooltip');
  tip.id = `${clip}-tip`;
  tip.hidden = true;
  const wrap = document.createElement('div');
  wrap.className = 'tl-wrap';
  wrap.append(svg, energySvg, tip);
  const legend = document.createElement('p');
  legend.className = 'tl-legend hint';
  const items = [
    ['window', 'communication window'],
    ['fine', 'behavior (fine plan)'],
    ['inserted', 'inserted by the planner'],
    ['coarse', 'coarse plan'],
    ...(other
      ? [['compare', 'compared iteration'], ['changed', 'changed since it'], ['added', 'added since it'], ['coarse-changed', 'coarse span changed']]
      : []),
    ['selected', 'chosen finding'],
    ['floor', 'energy floor'],
    ['threshold', 'behavior threshold'],
    ['breach', 'breach'],
  ];
  for (const [k, text] of items) {
    const item = document.createElement('span');
    item.className = 'lg';
    const sw = document.createElement('span');
    sw.className = `sw sw-${k}`;
    item.append(sw, ` ${text}`);
    legend.append(item);
  }
  root.replaceChildren(toolbar, wrap, legend);

  const ctl = { drawMs: 0, select, setView, keep, restore, redraw: () => draw(), svg, energySvg };

  /** What the operator did to this view (range, opened bars, the focused bar), for `restore`. */
  function keep() {
    return { t0: state.t0, t1: state.t1, expanded: [...state.expanded], focus: state.focus, focused: svg.contains(document.activeElement) };
  }
  /** Takes back what `keep` gave (from a drawing of the same plan that this one replaces). */
  function restore(k) {
    for (const id of k.expanded) if (d.byId.has(id)) state.expanded.add(id);
    state.focus = k.focus && d.byId.has(k.focus) ? k.focus : null;
    setView(k.t0, k.t1);
    if (k.focused) refocus();
  }

  // --- Geometry ---------------------------------------------------------------------------

  let width = 0;
  const visible = (a, b) => b >= state.t0 && a <= state.t1;
  const x = (t) => GUTTER + ((t - state.t0) / (state.t1 - state.t0)) * (width - GUTTER - RIGHT);
  const tAt = (px) => state.t0 + ((px - GUTTER) / (width - GUTTER - RIGHT)) * (state.t1 - state.t0);

  function setView(t0, t1) {
    const minSpan = 10 * SEC;
    const maxSpan = (full[1] - full[0]) * 3;
    let span = Math.min(Math.max(t1 - t0, minSpan), maxSpan);
    const mid = (t0 + t1) / 2;
    t0 = mid - span / 2;
    t1 = mid + span / 2;
    state.t0 = t0;
    state.t1 = t1;
    draw();
  }
  function zoom(f, at) {
    const c = at ?? (state.t0 + state.t1) / 2;
    setView(c - (c - state.t0) * f, c + (state.t1 - c) * f);
  }
  function pan(frac) {
    const dt = (state.t1 - state.t0) * frac;
    setView(state.t0 + dt, state.t1 + dt);
  }

  // --- Drawing ----------------------------------------------------------------------------

  function barLabel(text, x0, x1, y, h, cls) {
    const w = x1 - x0;
    if (w < 28) return null;
    const max = Math.floor((w - 6) / 6.6);
    const t = text.length > max ? `${text.slice(0, Math.max(1, max - 1))}…` : text;
    return s('text', { x: x0 + 3, y: y + h / 2 + 4, class: cls }, t);
  }

  function draw() {
    const started = performance.now();
    // The bars are replaced: a focused bar is focused again once drawn (a drawing that is not
    // the operator's, such as the margins' colours arriving, must not drop the keyboard focus).
    const active = document.activeElement;
    const hadFocus = svg.contains(active) && active.dataset?.testid === 'timeline-behavior';
    if (hadFocus && !state.focus) state.focus = active.dataset.id;
    width = Math.max(480, Math.floor(wrap.clientWidth || root.clientWidth || 1000));
    const expandedRows = state.expanded.size > 0;
    // Lanes, top to bottom.
    let y = AXIS + 6;
    const lanes = [];
    const fineY = y;
    lanes.push(['Fine plan', fineY, d.rows * ROW]);
    y += d.rows * ROW;
    let instrY = null;
    if (expandedRows) {
      instrY = y + 2;
      lanes.push(['Instructions', instrY, INSTR_ROW]);
      y += INSTR_ROW + 4;
    }
    const coarseY = y + 8;
    lanes.push(['Coarse plan', coarseY, THIN]);
    y = coarseY + THIN;
    let compareY = null;
    if (other) {
      compareY = y + 10;
      lanes.push([options.compare.label, compareY, THIN]);
      y = compareY + THIN;
    }
    const height = y + 18;

    const frag = document.createDocumentFragment();
    frag.append(
      s('defs', null,
        s('clipPath', { id: clip }, s('rect', { x: GUTTER, y: 0, width: width - GUTTER - RIGHT, height })),
        s('pattern', { id: hatch, width: 6, height: 6, patternUnits: 'userSpaceOnUse', patternTransform: 'rotate(45)' },
          s('rect', { width: 6, height: 6, class: 'tl-hatch-bg' }),
          s('line', { x1: 0, y1: 0, x2: 0, y2: 6, class: 'tl-hatch-line' }))),
      s('rect', { x: 0, y: 0, width, height, class: 'tl-bg' }),
    );
    // Windows (all of them, clipped; the label where it fits).
    const plot = s('g', { 'clip-path': `url(#${clip})` });
    for (const w of d.windows) {
      const x0 = Math.max(x(w.start), GUTTER - 1);
      const x1 = Math.min(x(w.end), width - RIGHT + 1);
      const rect = s('rect', {
        x: x0, y: AXIS, width: Math.max(0, x1 - x0), height: height - AXIS,
        class: 'tl-window', 'data-testid': 'timeline-window', 'data-index': w.w.index,
        'aria-label': `communication window ${w.w.index}: ${w.w.start} to ${w.w.end}`,
      });
      plot.append(rect);
      if (x1 - x0 > 90) plot.append(s('text', { x: x0 + 4, y: height - 4, class: 'tl-window-label' }, `window ${w.w.index}`));
    }
    // Axis: ticks and grid.
    const { step, ticks: ts } = ticks(state.t0, state.t1, width - GUTTER - RIGHT);
    const axis = s('g', { class: 'tl-axis' });
    let prev = null;
    for (const t of ts) {
      const px = x(t);
      const [a, b] = tickLabel(t, step, prev);
      prev = t;
      plot.append(s('line', { x1: px, x2: px, y1: AXIS, y2: height, class: 'tl-grid' }));
      axis.append(s('line', { x1: px, x2: px, y1: AXIS - 6, y2: AXIS, class: 'tl-tick' }));
      axis.append(s('text', { x: px, y: AXIS - 9, class: 'tl-tick-label', 'text-anchor': 'middle' }, a));
      if (b) axis.append(s('text', { x: px, y: AXIS - 24, class: 'tl-tick-date', 'text-anchor': 'middle' }, b));
    }
    axis.append(s('line', { x1: GUTTER, x2: width - RIGHT, y1: AXIS, y2: AXIS, class: 'tl-axis-line' }));
    axis.append(s('text', { x: 6, y: AXIS - 9, class: 'tl-axis-title' }, 'UTC'));
    // Lane labels and separators.
    const labels = s('g', { class: 'tl-lanes' });
    for (const [name, ly, lh] of lanes) {
      labels.append(s('text', { x: 6, y: ly + lh / 2 + 4, class: 'tl-lane-label' }, name));
    }
    // Coarse-to-fine shift connectors, then coarse bars.
    const coarse = s('g', { class: 'tl-coarse-lane' });
    for (const b of d.behaviors) {
      if (!b.coarse || !visible(Math.min(b.coarse.start, b.start), Math.max(b.coarse.end, b.end))) continue;
      const c0 = x(b.coarse.start);
      const c1 = x(b.coarse.end);
      coarse.append(s('rect', {
        x: c0, y: coarseY, width: Math.max(1, c1 - c0), height: THIN, class: `tl-coarse${marks.has(b.id) ? ' marked' : ''}`,
        'data-testid': 'timeline-coarse', 'data-id': b.id,
      }));
      const f0 = x(b.start);
      if (Math.abs(f0 - c0) >= 2) {
        coarse.append(s('line', { x1: f0, y1: fineY + b.row * ROW + ROW - 3, x2: c0, y2: coarseY, class: 'tl-shift' }));
      }
    }
    // The compared iteration.
    const cmp = s('g', { class: 'tl-compare-lane' });
    if (other) {
      for (const b of other.behaviors) {
        if (!visible(b.start, b.end)) continue;
        const x0 = x(b.start);
        const removed = !d.byId.has(b.id);
        cmp.append(s('rect', {
          x: x0, y: compareY, width: Math.max(1, x(b.end) - x0), height: THIN,
          class: `tl-compare${b.b.inserted ? ' inserted' : ''}${removed ? ' removed' : ''}`, 'data-testid': 'timeline-compare', 'data-id': b.id,
        }));
      }
    }
    // The fine plan's bars.
    const bars = s('g', { class: 'tl-bars' });
    const instr = s('g', { class: 'tl-instructions' });
    // One bar is in the tab order (roving tabindex): the focused one if in view, else the first in view.
    const focused = state.focus && d.byId.get(state.focus);
    const tabbable = focused && visible(focused.start, focused.end) ? focused.id : d.behaviors.find((b) => visible(b.start, b.end))?.id;
    for (const b of d.behaviors) {
      const by = fineY + b.row * ROW + 3;
      const bh = ROW - 6;
      const x0 = x(b.start);
      const x1 = x(b.end);
      const inView = visible(b.start, b.end);
      const cls = ['tl-bar'];
      if (b.b.inserted) cls.push('inserted');
      if (marks.has(b.id)) cls.push(marks.get(b.id));
      const extra = options.classOf?.(b.id);
      if (extra) cls.push(extra);
      if (state.selected === b.id) cls.push('selected');
      if (state.expanded.has(b.id)) cls.push('expanded');
      const focusable = b.id === tabbable;
      // Bars out of view stay in the DOM (every behavior is counted), with no width.
      const g = s('g', {
        class: cls.join(' '),
        'data-testid': 'timeline-behavior',
        'data-id': b.id,
        'data-inserted': b.b.inserted ? 'true' : 'false',
        tabindex: focusable ? '0' : '-1',
        role: 'button',
        'aria-expanded': state.expanded.has(b.id) ? 'true' : 'false',
        'aria-label': `${b.b.behavior} ${b.id}${b.b.inserted ? ' (inserted)' : ''}, ${b.b.start} to ${b.b.end}, ` +
          `energy ${b.b.energy_start} to ${b.b.energy_end} %`,
        'aria-describedby': tip.id,
      });
      if (inView) {
        const xa = Math.max(x0, GUTTER - 2);
        const xb = Math.min(Math.max(x1, x0 + 2), width - RIGHT + 2);
        g.append(s('rect', { x: xa, y: by, width: Math.max(2, xb - xa), height: bh, rx: 2, class: 'tl-bar-rect' }));
        if (b.b.inserted) g.append(s('rect', { x: xa, y: by, width: Math.max(2, xb - xa), height: bh, rx: 2, fill: `url(#${hatch})`, class: 'tl-bar-hatch' }));
        const label = barLabel(`${b.b.behavior} ${b.id}`, xa, xb, by, bh, 'tl-bar-label');
        if (label) g.append(label);
      }
      bars.append(g);
      if (instrY !== null && state.expanded.has(b.id) && inView) {
        for (const [k, it] of b.instructions.entries()) {
          if (!visible(it.start, it.end)) continue;
          const i0 = x(it.start);
          const i1 = Math.max(x(it.end), i0 + 1);
          const ig = s('g', {
            class: `tl-instr${k % 2 ? ' odd' : ''}`, 'data-testid': 'timeline-instruction', 'data-id': b.id, 'data-k': k,
          });
          ig.append(s('rect', { x: i0, y: instrY, width: i1 - i0, height: INSTR_ROW - 2, class: 'tl-instr-rect' }));
          const lab = barLabel(it.x.name, i0, i1, instrY, INSTR_ROW - 2, 'tl-instr-label');
          if (lab) ig.append(lab);
          instr.append(ig);
        }
      }
    }
    plot.append(coarse, cmp, bars, instr);
    frag.append(plot, axis, labels);
    svg.setAttribute('width', width);
    svg.setAttribute('height', height);
    svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
    svg.replaceChildren(frag);
    if (hadFocus) refocus();
    drawEnergy();
    range.textContent = `Showing ${stamp(state.t0)} – ${stamp(state.t1)} UTC (${duration(state.t1 - state.t0)})`;
    range.dataset.t0 = iso(state.t0);
    range.dataset.t1 = iso(state.t1);
    allBtn.setAttribute('aria-pressed', String(state.expanded.size > 0 && state.expanded.size === d.behaviors.length));
    ctl.drawMs = performance.now() - started;
    svg.dataset.drawMs = ctl.drawMs.toFixed(1);
    svg.dataset.draws = String(Number(svg.dataset.draws ?? 0) + 1);
  }

  function drawEnergy() {
    const top = 10;
    const bottom = ENERGY_H - 22;
    const ey = (e) => bottom - (Math.max(0, Math.min(100, e)) / 100) * (bottom - top);
    const frag = document.createDocumentFragment();
    frag.append(
      s('defs', null, s('clipPath', { id: eclip }, s('rect', { x: GUTTER, y: 0, width: width - GUTTER - RIGHT, height: ENERGY_H }))),
      s('rect', { x: 0, y: 0, width, height: ENERGY_H, class: 'tl-bg' }),
    );
    const plot = s('g', { 'clip-path': `url(#${eclip})` });
    for (const w of d.windows) {
      const x0 = Math.max(x(w.start), GUTTER - 1);
      const x1 = Math.min(x(w.end), width - RIGHT + 1);
      if (x1 > x0) plot.append(s('rect', { x: x0, y: top, width: x1 - x0, height: bottom - top, class: 'tl-window' }));
    }
    const { ticks: ts } = ticks(state.t0, state.t1, width - GUTTER - RIGHT);
    for (const t of ts) plot.append(s('line', { x1: x(t), x2: x(t), y1: top, y2: bottom, class: 'tl-grid' }));
    const yaxis = s('g', { class: 'tl-axis' });
    for (const e of [0, 25, 50, 75, 100]) {
      yaxis.append(s('line', { x1: GUTTER, x2: width - RIGHT, y1: ey(e), y2: ey(e), class: 'tl-grid' }));
      yaxis.append(s('text', { x: GUTTER - 6, y: ey(e) + 4, 'text-anchor': 'end', class: 'tl-tick-label' }, `${e} %`));
    }
    yaxis.append(s('text', { x: 6, y: top + 12, class: 'tl-axis-title' }, 'Energy'));
    // The charge: only the points in view, plus one on each side.
    const pts = d.energy;
    let i0 = 0;
    while (i0 < pts.length - 1 && pts[i0 + 1].t < state.t0) i0++;
    let i1 = pts.length - 1;
    while (i1 > 0 && pts[i1 - 1].t > state.t1) i1--;
    let path = '';
    const breach = [];
    const floor = data.floor;
    for (let i = i0; i <= i1; i++) {
      const p = pts[i];
      path += `${i === i0 ? 'M' : 'L'}${x(p.t).toFixed(1)},${ey(p.e).toFixed(1)}`;
      if (i > i0 && (p.e < floor || pts[i - 1].e < floor)) {
        breach.push(`M${x(pts[i - 1].t).toFixed(1)},${ey(pts[i - 1].e).toFixed(1)}L${x(p.t).toFixed(1)},${ey(p.e).toFixed(1)}`);
      }
    }
    if (path) plot.append(s('path', { d: path, class: 'energy-line', 'data-testid': 'energy-line' }));
    // Each behavior's threshold over its span; a start below it is a breach.
    for (const b of d.behaviors) {
      const th = d.thresholds.get(b.id);
      if (th === undefined || !visible(b.start, b.end)) continue;
      const x0 = x(b.start);
      plot.append(s('line', {
        x1: x0, x2: Math.max(x(b.end), x0 + 3), y1: ey(th), y2: ey(th), class: 'energy-threshold', 'data-testid': 'energy-threshold', 'data-id': b.id,
      }));
      if (b.b.energy_start < th - 1e-9) {
        plot.append(s('circle', { cx: x0, cy: ey(b.b.energy_start), r: 4, class: 'energy-breach-point', 'data-testid': 'energy-breach' }));
      }
    }
    if (breach.length) plot.append(s('path', { d: breach.join(''), class: 'energy-breach', 'data-testid': 'energy-breach' }));
    plot.append(s('line', { x1: GUTTER, x2: width - RIGHT, y1: ey(floor), y2: ey(floor), class: 'energy-floor', 'data-testid': 'energy-floor' }));
    const floorLabel = s('text', { x: width - RIGHT - 4, y: ey(floor) - 4, 'text-anchor': 'end', class: 'energy-floor-label' }, `floor ${floor} %`);
    frag.append(plot, yaxis, floorLabel);
    energySvg.setAttribute('width', width);
    energySvg.setAttribute('height', ENERGY_H);
    energySvg.setAttribute('viewBox', `0 0 ${width} ${ENERGY_H}`);
    energySvg.replaceChildren(frag);
  }

  // --- Tooltip ----------------------------------------------------------------------------

  function tipFor(el) {
    const id = el.dataset.id;
    const b = d.byId.get(id) ?? other?.byId.get(id);
    if (!b) return null;
    const lines = [];
    if (el.dataset.testid === 'timeline-instruction') {
      const it = b.instructions[Number(el.dataset.k)];
      lines.push([`${it.x.name}`, `instruction ${Number(el.dataset.k) + 1} of ${b.b.behavior} ${id}`]);
      lines.push(['Start', `${it.x.start}`], ['End', `${it.x.end}`], ['Duration', duration(it.end - it.start)], ['Parameters', paramsText(it.x.params)]);
      return lines;
    }
    const mine = d.byId.get(id);
    const inOther = el.dataset.testid === 'timeline-compare';
    const src = inOther ? other.byId.get(id) : mine;
    lines.push([`${src.b.behavior} ${id}`, (src.b.inserted ? 'inserted by the planner' : '') + (inOther ? ` — ${options.compare.label}` : '')]);
    if (el.dataset.testid === 'timeline-coarse') {
      lines.push(['Coarse start', iso(src.coarse.start)], ['Coarse end', iso(src.coarse.end)], ['Coarse duration', duration(src.coarse.end - src.coarse.start)]);
      lines.push(['Fine start', `${src.b.start} (${shift(src.start - src.coarse.start)})`]);
      return lines;
    }
    lines.push(['Start', src.b.start], ['End', src.b.end], ['Duration', duration(src.end - src.start)]);
    lines.push(['Energy', `${src.b.energy_start} → ${src.b.energy_end} %`]);
    const th = (inOther ? other : d).thresholds.get(id);
    if (th !== undefined) lines.push(['Threshold', `${th} % at the start`]);
    if (src.coarse) {
      lines.push(['Coarse', `${iso(src.coarse.start)}; fine − coarse: start ${shift(src.start - src.coarse.start)}, duration ${shift(src.end - src.start - (src.coarse.end - src.coarse.start))}`]);
    }
    lines.push(['Parameters', paramsText(src.b.params)]);
    if (src.b.note) lines.push(['Note', src.b.note]);
    if (!inOther) lines.push(['', `${src.instructions.length} instructions — ${state.expanded.has(id) ? 'Enter or click hides them' : 'Enter or click shows them'}`]);
    return lines;
  }

  function showTip(el, px, py) {
    const lines = tipFor(el);
    if (!lines) return hideTip();
    tip.replaceChildren();
    for (const [k, v] of lines) {
      const p = document.createElement('div');
      if (k) {
        const b = document.createElement('strong');
        b.textContent = `${k}${v ? ': ' : ''}`;
        p.append(b);
      }
      p.append(v ?? '');
      tip.append(p);
    }
    tip.hidden = false;
    const box = wrap.getBoundingClientRect();
    let left = px - box.left + 14;
    let top = py - box.top + 18;
    const tw = tip.offsetWidth;
    if (left + tw > box.width - 4) left = Math.max(4, box.width - tw - 4);
    tip.style.left = `${left}px`;
    tip.style.top = `${top}px`;
    state.tip = el;
  }
  function hideTip() {
    tip.hidden = true;
    state.tip = null;
  }
  const target = (e) => e.target.closest?.('[data-id]');

  // The behavior under the pointer or the focus, for `options.onHover` (the site map).
  let hovered = null;
  const hover = (id) => {
    if (id === hovered) return;
    hovered = id;
    options.onHover?.(id);
  };
  svg.addEventListener('pointerover', (e) => {
    const el = target(e);
    if (el && !drag) showTip(el, e.clientX, e.clientY);
    else if (!el) hideTip();
    hover(el?.dataset.id ?? null);
  });
  svg.addEventListener('pointerleave', () => {
    hideTip();
    hover(null);
  });
  svg.addEventListener('focusin', (e) => {
    const el = target(e);
    hover(el?.dataset.id ?? null);
    if (!el) return hideTip();
    const r = el.getBoundingClientRect();
    showTip(el, Math.max(r.left, svg.getBoundingClientRect().left + GUTTER), r.bottom - 10);
  });
  svg.addEventListener('focusout', () => {
    hideTip();
    hover(null);
  });

  // --- Pointer: wheel zoom, drag pan, click expands -----------------------------------------

  let drag = null;
  svg.addEventListener('wheel', (e) => {
    e.preventDefault();
    const r = svg.getBoundingClientRect();
    const at = tAt(e.clientX - r.left);
    zoom(e.deltaY > 0 ? 1.25 : 0.8, Math.min(Math.max(at, state.t0), state.t1));
  }, { passive: false });
  svg.addEventListener('pointerdown', (e) => {
    if (e.button !== 0) return;
    drag = { x: e.clientX, t0: state.t0, t1: state.t1, moved: false, el: target(e) };
    svg.setPointerCapture(e.pointerId);
  });
  svg.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x;
    if (Math.abs(dx) > 3) drag.moved = true;
    if (!drag.moved) return;
    hideTip();
    const dt = (dx / (width - GUTTER - RIGHT)) * (drag.t1 - drag.t0);
    state.t0 = drag.t0 - dt;
    state.t1 = drag.t1 - dt;
    draw();
  });
  const endDrag = (e) => {
    if (!drag) return;
    const d0 = drag;
    drag = null;
    if (!d0.moved && d0.el && d0.el.dataset.testid === 'timeline-behavior') {
      toggle(d0.el.dataset.id);
      if (e.type === 'pointerup') activate(d0.el.dataset.id);
    }
  };
  svg.addEventListener('pointerup', endDrag);
  svg.addEventListener('pointercancel', () => { drag = null; });

  function toggle(id) {
    if (state.expanded.has(id)) state.expanded.delete(id);
    else state.expanded.add(id);
    state.focus = id;
    draw();
    refocus();
  }
  function activate(id) {
    state.focus = id;
    options.onSelect?.(id);
  }
  function refocus() {
    if (!state.focus) return;
    const el = svg.querySelector(`[data-testid="timeline-behavior"][data-id="${CSS.escape(state.focus)}"]`);
    if (el) {
      for (const o of svg.querySelectorAll('[data-testid="timeline-behavior"][tabindex="0"]')) if (o !== el) o.setAttribute('tabindex', '-1');
      el.setAttribute('tabindex', '0');
      el.focus({ preventScroll: true });
    }
  }

  // --- Keyboard -----------------------------------------------------------------------------

  svg.addEventListener('keydown', (e) => {
    const onBar = e.target.dataset?.testid === 'timeline-behavior';
    const k = e.key;
    let handled = true;
    if (k === '+' || k === '=') zoom(0.5);
    else if (k === '-' || k === '_') zoom(2);
    else if (k === 'Home' || k === '0') setView(full[0], full[1]);
    else if (k === 'PageUp') pan(-0.5);
    else if (k === 'PageDown') pan(0.5);
    else if ((k === 'ArrowLeft' || k === 'ArrowRight') && onBar && !e.shiftKey) {
      const i = d.byId.get(e.target.dataset.id).i;
      const next = d.behaviors[i + (k === 'ArrowLeft' ? -1 : 1)];
      if (next) {
        state.focus = next.id;
        if (next.end < state.t0 || next.start > state.t1) {
          const span = state.t1 - state.t0;
          const c = (next.start + next.end) / 2;
          state.t0 = c - span / 2;
          state.t1 = c + span / 2;
        }
        draw();
      }
    } else if (k === 'ArrowLeft') pan(-0.1);
    else if (k === 'ArrowRight') pan(0.1);
    else if ((k === 'Enter' || k === ' ') && onBar) {
      toggle(e.target.dataset.id);
      activate(e.target.dataset.id);
    } else if (k === 'Escape') hideTip();
    else handled = false;
    if (handled) {
      e.preventDefault();
      // Drawing replaced the bars: focus the same (or the newly chosen) one again.
      if (onBar) refocus();
    }
  });

  /** Highlights behavior `id` (a finding, a diff row) and brings it into view. */
  function select(id) {
    state.selected = id;
    const b = d.byId.get(id);
    if (b && (b.end < state.t0 || b.start > state.t1 || b.end - b.start > state.t1 - state.t0)) {
      const span = Math.max(state.t1 - state.t0, (b.end - b.start) * 1.5);
      const c = (b.start + b.end) / 2;
      state.t0 = c - span / 2;
      state.t1 = c + span / 2;
    }
    draw();
  }

  let resizeTimer = null;
  const onResize = () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => { if (svg.isConnected) draw(); else window.removeEventListener('resize', onResize); }, 100);
  };
  window.addEventListener('resize', onResize);
  draw();
  return ctl;
}
