// The accepted command sequence: its sign-off box, the CSV download, the uplink packages
// per communication window and the table of time-tagged commands.

import { api, download } from './api.js';
import { fill, h, showProblem, time } from './dom.js';
import { signoffBox } from './signoff.js';

/** Reads the accepted command sequence at the session's revision and draws it. */
export async function loadCommands(view) {
  const revision = view.session?.revision;
  view.commandsRevision = revision;
  const csv = `${view.base}/commands.csv`;
  let seq, uplink;
  try {
    [seq, uplink] = await Promise.all([api('GET', `${view.base}/commands`), api('GET', `${view.base}/uplink`)]);
  } catch (err) {
    view.commandsRevision = undefined;
    showProblem(view.el.commands, err);
    return;
  }
  if (view.commandsRevision !== revision) return; // a newer load is under way
  fill(
    view.el.commands,
    signoffBox(view, seq, uplink),
    h(
      'p',
      null,
      `${seq.commands.length} time-tagged commands. `,
      h(
        'a',
        {
          href: csv,
          id: 'commands-csv',
          onclick: (e) => {
            e.preventDefault();
            download(csv, `commands-${view.id}.csv`).catch((err) => showProblem(view.el.commands, err));
          },
        },
        'Download commands.csv',
      ),
    ),
    uplinkView(view, seq, uplink),
    h(
      'table',
      { class: 'command-table' },
      h('caption', null, 'Commands in time order'),
      h('thead', null, h('tr', null, ['Seq', 'Start (UTC)', 'End (UTC)', 'Behavior', 'Instruction', 'Parameters', 'Stem', 'Bytes', 'Package'].map((t) => h('th', { scope: 'col' }, t)))),
      h(
        'tbody',
        null,
        seq.commands.map((c) =>
          h(
            'tr',
            null,
            h('td', { class: 'n' }, String(c.seq)),
            h('td', null, time(c.start)),
            h('td', null, time(c.end)),
            h('td', null, h('code', null, c.behavior_id), ' ', c.behavior ?? ''),
            h('td', null, c.name),
            h('td', null, h('code', { class: 'params' }, JSON.stringify(c.params))),
            h('td', null, c.stem ? h('code', null, c.stem) : '—'),
            h('td', { class: 'n' }, c.bytes ?? '—'),
            h('td', { class: 'n' }, c.package ?? '—'),
          ),
        ),
      ),
    ),
  );
}

/** Seq numbers as ranges: `[1, 2, 3, 7]` gives `1–3, 7`. */
function ranges(seqs) {
  const out = [];
  for (const s of seqs) {
    const last = out[out.length - 1];
    if (last && s === last[1] + 1) last[1] = s;
    else out.push([s, s]);
  }
  return out.map(([a, b]) => (a === b ? String(a) : `${a}–${b}`)).join(', ');
}

/** The uplink packages per communication window: the bytes used against the window's capacity, each package's send time, size and commands. */
function uplinkView(view, seq, uplink) {
  const bySeq = new Map(seq.commands.map((c) => [c.seq, c]));
  if (uplink.packages.length === 0) {
    return h('div', { 'data-testid': 'uplink', class: 'uplink' }, h('p', { class: 'hint' }, 'No uplink packages: the library has no command dictionary.'));
  }
  return h(
    'div',
    { 'data-testid': 'uplink', class: 'uplink' },
    h('h4', null, `Uplink: ${uplink.packages.length} packages`),
    h('p', null, 'SHA-256 of the uplink manifest ', h('code', { id: 'uplink-sha256' }, uplink.uplink_sha256 ?? '—')),
    uplink.windows.map((w) => {
      const packages = uplink.packages.filter((p) => p.window === w.window);
      const share = w.capacity_bytes > 0 ? (100 * w.used_bytes) / w.capacity_bytes : 0;
      return h(
        'section',
        { class: 'uplink-window', 'data-testid': 'uplink-window', 'data-window': w.window, 'aria-label': `Window ${w.window}` },
        h('p', null, h('strong', null, `Window ${w.window}`), ' ', time(w.start), ' – ', time(w.end), ` at ${w.uplink_bps} bit/s`),
        h(
          'p',
          { class: 'uplink-bar' },
          h('meter', { min: '0', max: String(Math.max(w.capacity_bytes, 1)), value: String(w.used_bytes), 'aria-label': `Window ${w.window}: bytes used of capacity` }),
          ` ${w.used_bytes} of ${w.capacity_bytes} bytes (${share < 0.01 && share > 0 ? '<0.01' : share.toFixed(2)} %)`,
        ),
        packages.length === 0
          ? h('p', { class: 'hint' }, 'Nothing is sent in this window.')
          : h(
              'ol',
              { class: 'uplink-packages' },
              packages.map((p) => {
                const stems = [...new Set(p.commands.map((s) => bySeq.get(s)?.stem).filter(Boolean))];
                return h(
                  'li',
                  { 'data-testid': 'uplink-package', 'data-package': p.package, value: String(p.package) },
                  h('strong', null, `Package ${p.package}`),
                  ': sent ',
                  time(p.uplink_start),
                  ' – ',
                  time(p.uplink_end),
                  `, ${p.bytes} bytes, commands ${ranges(p.commands)} (${p.commands.length}): `,
                  h('code', null, stems.join(' ')),
                  ' ',
                  h('a', { href: `${view.base}/uplink/${p.package}/seq.json`, class: 'seqjson' }, 'SeqJSON'),
                  ' SHA-256 ',
                  h('code', { class: 'hash' }, p.sha256.slice(0, 12)),
                );
              }),
            ),
      );
    }),
    h('p', null, h('a', { href: `${view.base}/uplink/day.seq.json`, id: 'day-seqjson' }, 'The whole day as SeqJSON')),
  );
}
