// The artifacts of an iteration (coarse plan, PDDL in both forms, planner output, fine plan,
// report): links that show one in a viewer, with its download.

import { download, getText } from './api.js';
import { fill, h, showProblem } from './dom.js';

/** Links to the artifacts of iteration `n` of the session at `base`, shown in `viewer`. */
export function artifactLinks(base, n, names, viewer) {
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
    name.endsWith('.extended.pddl') ? `${base}/iterations/${n}/${name.replace('.extended', '')}?form=extended` : `${base}/iterations/${n}/${name}`;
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
