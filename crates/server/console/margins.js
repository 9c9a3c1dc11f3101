// Margins of an accepted session's fine plan (issue 13): `GET .../iterations/{n}/margins`,
// the overall p_success shown under the timeline and each behavior's risk as a class of its
// bar (`risk-none`, `risk-low`, `risk-medium`, `risk-high`), through the timeline's
// `classOf` hook.

import { api } from './api.js';
import { fill, h, showProblem } from './dom.js';

/** The risk class of a behavior's margins: the larger of its two probabilities. */
export function riskClass(b) {
  const p = Math.max(b.p_window_miss ?? 0, b.p_energy_floor ?? 0);
  if (p >= 0.1) return 'risk-high';
  if (p >= 0.01) return 'risk-medium';
  if (p > 0) return 'risk-low';
  return 'risk-none';
}

const pct = (p) => `${(100 * p).toFixed(p > 0 && p < 0.001 ? 3 : 1)} %`;

/**
 * Fetches the margins of iteration `n` (session path `base`) into `root`, fills `risk` (a Map
 * of behavior id to risk class) and calls `redraw()` so the timeline colours its bars.
 * Resolves to the margins, or null when they could not be had (the problem is shown).
 */
export async function loadMargins(root, base, n, risk, redraw) {
  fill(root, h('span', { class: 'hint' }, 'Margins: sampling…'));
  let m;
  try {
    m = await api('GET', `${base}/iterations/${n}/margins?samples=10000&seed=1&spread=1`);
  } catch (err) {
    showProblem(root, err);
    return null;
  }
  risk.clear();
  for (const b of m.behaviors) risk.set(b.id, riskClass(b));
  const worst = [...m.behaviors]
    .map((b) => ({ id: b.id, p: Math.max(b.p_window_miss, b.p_energy_floor) }))
    .filter((b) => b.p > 0)
    .sort((a, b) => b.p - a.p)
    .slice(0, 3);
  fill(
    root,
    h('strong', null, 'Margins: p_success '),
    h('output', { 'data-testid': 'margins-p-success', 'data-value': String(m.p_success) }, m.p_success.toFixed(4)),
    ` over ${m.samples} samples (seed ${m.seed}, spread ${m.spread}: each instruction's duration and energy vary by the library's spreads). `,
    worst.length
      ? `Most at risk: ${worst.map((w) => `${w.id} ${pct(w.p)}`).join(', ')}. `
      : 'No behavior missed its window or the floor in any sample. ',
    h(
      'span',
      { class: 'margins-legend' },
      'Bars by risk: ',
      h('span', { class: 'risk-key risk-none' }, 'none'),
      ' ',
      h('span', { class: 'risk-key risk-low' }, '< 1 %'),
      ' ',
      h('span', { class: 'risk-key risk-medium' }, '1–10 %'),
      ' ',
      h('span', { class: 'risk-key risk-high' }, '≥ 10 %'),
    ),
  );
  redraw();
  return m;
}
