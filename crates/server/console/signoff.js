// After acceptance: the flight director's sign-off of the command sequence for uplink, and
// the latest telemetry reconciliation (predicted versus reported).

import { api } from './api.js';
import { fill, h, num, showProblem, time } from './dom.js';

/** The sign-off state of the served sequence, and the action when it is unsigned. */
export function signoffBox(view, seq, uplink) {
  const earlier = (view.session?.state?.signoffs ?? []).filter((so) => so.sha256 !== seq.sha256 || so.iteration !== seq.iteration);
  const error = h('div', { class: 'action-error', 'aria-live': 'assertive' });
  // With API keys the signer is the key's holder: the name may stay empty (a different
  // one is refused). Without keys it is required by the server, which says so.
  const name = h('input', { id: 'signoff-by', type: 'text', autocomplete: 'name', maxlength: '200', placeholder: 'your key\'s name' });
  const signers = seq.signers ?? [];
  const form =
    !seq.signed &&
    h(
      'form',
      {
        class: 'inline',
        onsubmit: async (e) => {
          e.preventDefault();
          await signOff(view, name.value, error);
        },
      },
      h('label', { for: 'signoff-by' }, 'Flight director'),
      name,
      h('button', { type: 'submit', id: 'signoff-button' }, 'Sign off for uplink'),
    );
  return h(
    'div',
    { id: 'signoff', class: `signoff ${seq.signed ? 'signed' : 'unsigned'}`, role: 'status' },
    h(
      'p',
      { class: 'signoff-state' },
      h('strong', null, seq.signed ? `Signed off for uplink by ${seq.signed_by}` : 'Not signed off for uplink'),
      seq.signed ? [' at ', time(seq.signed_at)] : signers.length === 0 ? ': no flight director has signed this command sequence.' : '.',
    ),
    (seq.quorum ?? 1) > 1 &&
      h(
        'p',
        { id: 'signoff-quorum' },
        `${seq.quorum} different signers needed. `,
        signers.length > 0 ? ['Signed by ', signers.map((so, i) => [i > 0 ? ', ' : '', so.by, ' (', time(so.signed_at), ')']), '. '] : 'No signature yet. ',
        seq.still_needed > 0 ? `${seq.still_needed} more needed.` : 'Complete.',
      ),
    h('p', null, `Iteration ${seq.iteration}, SHA-256 of commands.csv `, h('code', { id: 'plan-sha256' }, seq.sha256)),
    seq.uplink_sha256 &&
      h(
        'p',
        { class: 'hint' },
        'It covers each command\'s encoding, package and window. Uplink manifest ',
        h('code', { id: 'signoff-uplink-sha256' }, seq.uplink_sha256),
        (uplink?.packages ?? []).map((p) => [`; package ${p.package} `, h('code', null, p.sha256.slice(0, 12))]),
      ),
    earlier.length > 0 &&
      h(
        'p',
        { class: 'hint' },
        `Earlier sign-offs (${earlier.length}) are of other plans and do not cover this one: `,
        earlier.map((so, i) => [i > 0 ? '; ' : '', `iteration ${so.iteration} by ${so.by} (`, h('code', null, so.sha256.slice(0, 12)), ')']),
      ),
    form,
    error,
  );
}

/** Signs the sequence on screen off at the session's revision; a 409 is shown and the view refreshed. */
async function signOff(view, by, error) {
  const revision = view.session.revision;
  showProblem(error, null);
  try {
    const body = by.trim() === '' ? { revision } : { revision, by };
    const r = await api('POST', `${view.base}/signoff`, body);
    const more = r.signed ? '' : ` ${r.still_needed} more signature(s) needed.`;
    fill(view.el.note, `Signed off by ${r.by} at revision ${r.revision}: SHA-256 ${r.sha256}.${more}`);
  } catch (err) {
    const extra =
      err.code === 'stale_revision'
        ? `The sign-off was based on revision ${revision}, but the session is at revision ${err.details?.current ?? '?'}: check the commands shown now and sign again.`
        : null;
    showProblem(error, err, extra);
  }
  await view.refresh();
}

/** The latest telemetry reconciliation, if the rover has reported. */
export function reconciliationBox(view) {
  const recs = view.session?.state?.reconciliations ?? [];
  const r = recs[recs.length - 1];
  if (!r) return null;
  const shown = (v) => (v === null || v === undefined ? 'not reported' : typeof v === 'object' ? JSON.stringify(v) : String(v));
  return h(
    'div',
    { id: 'reconciliation', class: 'reconciliation' },
    h(
      'p',
      null,
      h('strong', null, `Telemetry at `),
      time(r.at),
      ` (done: ${r.completed.length > 0 ? r.completed.join(', ') : 'nothing'}), against iteration ${r.iteration}: `,
      r.replanned ? `beyond tolerance, planned again from the report (iteration ${r.new_iteration} on).` : 'within tolerance, the plan stands.',
    ),
    h(
      'table',
      { class: 'findings-table' },
      h('caption', null, 'Predicted versus reported'),
      h('thead', null, h('tr', null, ['Item', 'Field', 'Predicted', 'Reported', 'Delta', 'Tolerance', ''].map((t) => h('th', { scope: 'col' }, t)))),
      h(
        'tbody',
        null,
        r.findings.map((f) =>
          h(
            'tr',
            { class: f.beyond_tolerance ? 'beyond' : null },
            h('td', null, f.item),
            h('td', null, f.field),
            h('td', null, shown(f.predicted)),
            h('td', null, shown(f.actual)),
            h('td', { class: 'n' }, num(f.delta, 3)),
            h('td', { class: 'n' }, String(f.tolerance)),
            h('td', null, f.beyond_tolerance ? 'beyond tolerance' : 'within'),
          ),
        ),
      ),
    ),
  );
}
