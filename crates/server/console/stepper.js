// The stage stepper (the numbered stages, awaiting revision, the end reached) and the facts
// of the session (stage, status, revision, what it waits for, job and library).

import { fill, h, time } from './dom.js';
import { stageName, stages } from './stages.js';

export function renderStepper(view, s) {
  const all = stages();
  const numbered = all.filter((st) => st.number);
  // The others: awaiting revision, then the ends (accepted, cancelled, failed).
  const revision = all.find((st) => st.id === 'awaiting_revision');
  const ends = all.filter((st) => !st.number && st !== revision);
  const at = numbered.find((st) => st.id === s.stage)?.number;
  const pastSeven = s.stage === 'awaiting_revision' || s.stage === 'accepted';
  const steps = numbered.map((st) => {
    const state = st.id === s.stage ? 'current' : (at && st.number < at) || (pastSeven && s.state?.has_fine_plan) ? 'done' : 'todo';
    return [st, stageName(st.id), state];
  });
  if (revision) steps.push([revision, revision.label, s.stage === revision.id ? 'current' : 'todo']);
  const end = ends.find((st) => st.id === s.stage) ?? ends.find((st) => st.id === 'accepted');
  if (end) steps.push([end, end.label, s.stage === end.id ? 'current' : 'todo']);
  const words = { done: 'done', current: 'current stage', todo: 'not reached' };
  fill(
    view.el.stepper,
    steps.map(([st, label, state]) =>
      h(
        'li',
        { class: `${state} ${st.id}`, 'aria-current': state === 'current' ? 'step' : null, dataset: { stage: st.id, kind: st.kind } },
        h('span', { class: 'step-label' }, label),
        h('span', { class: 'visually-hidden' }, ` (${words[state]})`),
      ),
    ),
  );
}

export function renderFacts(view, s) {
  const wf = s.waiting_for;
  const lib = view.job?.library;
  const fact = (term, ...value) => [h('dt', null, term), h('dd', null, ...value)];
  fill(
    view.el.facts,
    fact('Stage', h('strong', { id: 'session-stage' }, stageName(s.stage)), ' ', h('code', null, s.stage)),
    fact('Status', h('span', { id: 'session-status' }, s.status)),
    fact('Revision', h('span', { id: 'session-revision' }, String(s.revision))),
    fact('Iteration', h('span', { id: 'session-iteration' }, String(s.iteration)), s.state?.max_iterations ? ` (limit ${s.state.max_iterations})` : ''),
    fact(
      'Waiting for',
      wf
        ? [wf.kind === 'worker' ? 'a worker (the stage runs by itself)' : 'the operator', ': ', wf.actions.map((a) => h('code', null, a)).flatMap((c, i) => (i ? [', ', c] : [c]))]
        : 'nothing (finished)',
    ),
    fact('Job', view.job ? [view.job.name ?? '(no name)', ' ', h('code', null, view.job.id)] : h('code', null, s.job_id)),
    lib && fact('Library', `${lib.name} ${lib.version}`),
    view.job && fact('Scenario start', time(view.job.scenario?.start)),
    fact('Created', time(s.created_at)),
    fact('Updated', time(s.updated_at)),
    fact(
      'Last error',
      s.last_error
        ? h('span', { class: 'problem-inline' }, h('code', null, s.last_error.code ?? 'error'), ': ', s.last_error.message ?? JSON.stringify(s.last_error))
        : 'none',
    ),
  );
}
