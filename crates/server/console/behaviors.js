// Stage 2's panel: the coarse behavior sequence, with its parameters, branch points and
// order editable where the session allows it.

import { h } from './dom.js';
import { proceedButton, valueEditor } from './forms.js';

// Stage 2: the expanded behavior sequence.
export function behaviorsPanel(view, s, can) {
  const list = s.state?.behaviors?.behaviors ?? [];
  const defs = new Map((view.library?.behaviors ?? []).map((b) => [b.name, b]));
  const ids = list.map((b) => b.id);
  const move = (i, d) => {
    const order = ids.slice();
    [order[i], order[i + d]] = [order[i + d], order[i]];
    view.act({ type: 'reorder', order }, `Move ${ids[i]}`);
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
          : Object.entries(b.params).map(([name, value]) => valueEditor({
              label: `Parameter ${name} of ${b.id}`,
              key: `bp-${b.id}-${name}`,
              name,
              value,
              enabled: can('set_behavior_parameter'),
              onset: (v) => view.act({ type: 'set_behavior_parameter', behavior: b.id, name, value: v }, `Parameter ${name} of ${b.id}`),
            })),
      ),
      h(
        'td',
        null,
        Object.keys(b.branches ?? {}).length === 0
          ? '—'
          : Object.entries(b.branches).map(([name, value]) => valueEditor({
              label: `Branch point ${name} of ${b.id}`,
              key: `br-${b.id}-${name}`,
              name,
              value,
              enabled: can('set_branch'),
              onset: (v) => view.act({ type: 'set_branch', behavior: b.id, name, value: v }, `Branch point ${name} of ${b.id}`),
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
    can('proceed') && proceedButton(view, 'Proceed to stages 3–7: instructions, expansion, PDDL, solving, consistency'),
  ];
}
