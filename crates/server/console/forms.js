// Controls shared by the stage panels (operations, behaviors): a value editor with its
// Set button, and the Proceed button.

import { h, parseValue, valueText } from './dom.js';

/** An input for a parameter or branch value, with its Set button (or the value as text). */
export function valueEditor({ label, key, name, value, enabled, onset }) {
  if (!enabled) return h('div', { class: 'param' }, h('code', null, name), ' = ', h('code', null, value === undefined ? '—' : valueText(value)));
  const input = h('input', {
    'aria-label': label,
    value: value === undefined ? '' : valueText(value),
    size: 8,
    spellcheck: 'false',
    dataset: { key: `${key}-input` },
    onkeydown: (e) => {
      if (e.key === 'Enter') {
        e.preventDefault();
        onset(parseValue(input.value));
      }
    },
  });
  return h(
    'div',
    { class: 'param' },
    h('span', { class: 'param-name' }, name),
    input,
    h('button', { type: 'button', dataset: { key: `${key}-set` }, 'aria-label': `Set ${label.charAt(0).toLowerCase()}${label.slice(1)}`, onclick: () => onset(parseValue(input.value)) }, 'Set'),
  );
}

/** The Proceed button (the caller shows it only when `proceed` is allowed). */
export function proceedButton(view, label) {
  return h(
    'p',
    { class: 'proceed' },
    h('button', { type: 'button', class: 'primary', dataset: { key: 'proceed' }, onclick: () => view.act({ type: 'proceed' }, 'Proceed') }, label),
  );
}
