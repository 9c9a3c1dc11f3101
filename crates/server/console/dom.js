// Small helpers to build the page: elements, error boxes, numbers and times.

/**
 * `h('button', {type: 'button', onclick}, 'Text')`: an element with attributes, properties
 * (`disabled`, `checked`, `value`, `hidden`), listeners (`on…`) and children (strings, nodes,
 * arrays; null and false are skipped).
 */
export function h(tag, props, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(props ?? {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k === 'class') el.className = v;
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k.startsWith('on')) el.addEventListener(k.slice(2), v);
    else if (k === 'disabled' || k === 'checked' || k === 'hidden' || k === 'selected') el[k] = true;
    else if (k === 'value') el.value = v;
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : String(c));
  }
}

/** Replaces the children of `el`. */
export function fill(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

/** A select of `options` (`[value, label]` pairs or strings) with `selected` chosen. */
export function select(props, options, selected) {
  const el = h('select', props);
  for (const o of options) {
    const [value, label] = Array.isArray(o) ? o : [o, o];
    el.append(h('option', { value, selected: value === selected }, label));
  }
  return el;
}

/**
 * An API error as the operator sees it: status, `code`, `message`, and what `details` says
 * (every fault's JSON pointer for 422s, the current revision for stale ones, ...).
 */
export function problemBox(err, extra) {
  const d = err.details;
  const faults = d && d.errors;
  const rest = d && typeof d === 'object' && !Array.isArray(faults) ? d : null;
  return h(
    'div',
    { class: 'problem', role: 'alert' },
    h(
      'p',
      null,
      h('strong', null, err.status ? `HTTP ${err.status} ` : '', h('code', { class: 'code' }, err.code)),
      ': ',
      err.message,
    ),
    Array.isArray(faults) &&
      h(
        'ul',
        { class: 'faults' },
        faults.map((f) =>
          h('li', null, h('code', null, f.path ?? '(document)'), ' ', f.message ?? JSON.stringify(f)),
        ),
      ),
    rest && h('p', { class: 'details' }, 'details: ', h('code', null, JSON.stringify(rest))),
    extra && h('p', null, extra),
  );
}

/** Shows `err` in `where` (or clears it when `err` is null). */
export function showProblem(where, err, extra) {
  fill(where, err ? problemBox(err, extra) : null);
}

/** A time as the API gives it, in a `<time>` element. */
export function time(iso) {
  return iso ? h('time', { datetime: iso }, iso) : '—';
}

/** `origin` (ISO 8601 UTC) plus `seconds`, as ISO 8601 UTC with milliseconds. */
export function isoAt(origin, seconds) {
  const t = Date.parse(origin);
  if (!Number.isFinite(t) || !Number.isFinite(seconds)) return '—';
  return new Date(t + Math.round(seconds * 1000)).toISOString();
}

/** A number with `digits` decimals. */
export function num(x, digits = 1) {
  return typeof x === 'number' && Number.isFinite(x) ? x.toFixed(digits) : '—';
}

/** A value of a parameter or branch point as text for an input. */
export function valueText(v) {
  return typeof v === 'string' ? v : JSON.stringify(v);
}

/** Reads an input's text as JSON when it is (3, true, "x", [1]), else as a string. */
export function parseValue(text) {
  const t = text.trim();
  try {
    return JSON.parse(t);
  } catch {
    return t;
  }
}

/** Reads a chosen file into a textarea. */
export function fileInto(input, textarea) {
  input.addEventListener('change', async () => {
    const f = input.files?.[0];
    if (f) textarea.value = await f.text();
  });
}
