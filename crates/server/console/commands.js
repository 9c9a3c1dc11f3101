// The accepted command sequence: its sign-off box, the CSV download and the table of
// time-tagged commands.

import { api, download } from './api.js';
import { fill, h, showProblem, time } from './dom.js';
import { signoffBox } from './signoff.js';

/** Reads the accepted command sequence at the session's revision and draws it. */
export async function loadCommands(view) {
  const revision = view.session?.revision;
  view.commandsRevision = revision;
  const csv = `${view.base}/commands.csv`;
  let seq;
  try {
    seq = await api('GET', `${view.base}/commands`);
  } catch (err) {
    view.commandsRevision = undefined;
    showProblem(view.el.commands, err);
    return;
  }
  if (view.commandsRevision !== revision) return; // a newer load is under way
  fill(
    view.el.commands,
    signoffBox(view, seq),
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
    h(
      'table',
      { class: 'command-table' },
      h('caption', null, 'Commands in time order'),
      h('thead', null, h('tr', null, ['Seq', 'Start (UTC)', 'End (UTC)', 'Behavior', 'Instruction', 'Parameters'].map((t) => h('th', { scope: 'col' }, t)))),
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
          ),
        ),
      ),
    ),
  );
}
