// Stage 1's panel: the operations of the plan, their options, parameters and order, and
// the form that adds one from the library; each control only where its action is allowed.

import { fill, h, parseValue, select, valueText } from './dom.js';
import { proceedButton, valueEditor } from './forms.js';

// Stage 1: operations, their options, parameters and order.
export function operationsPanel(view, s, can) {
  const ops = s.state?.operations?.operations ?? [];
  const defs = new Map((view.library?.operations ?? []).map((o) => [o.name, o]));
  const setOps = (list, what) =>
    view.act(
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
                onclick: () => view.act({ type: 'choose_option', operation: i, option: optionSelect.value }, `Option of operation ${n}`),
              },
              'Choose',
            ),
        ),
        desc && h('div', { class: 'hint' }, desc),
      ),
      h(
        'td',
        null,
        names.length === 0 ? '—' : names.map((name) => valueEditor({
          label: `Parameter ${name} of operation ${n}`,
          key: `op-${i}-${name}`,
          name,
          value: op.params?.[name],
          enabled: can('set_parameter'),
          onset: (value) => view.act({ type: 'set_parameter', operation: i, name, value }, `Parameter ${name} of operation ${n}`),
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
    can('set_operations') && addOperation(ops, defs, setOps),
    can('proceed') && proceedButton(view, 'Proceed to stage 2: coarse behavior sequence'),
  ];
}

/** The form to append an operation of the library (with its parameters) to the plan. */
function addOperation(ops, defs, setOps) {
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
