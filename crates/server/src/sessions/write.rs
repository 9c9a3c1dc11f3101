//! The store write of one transition: the slim state, the iteration artifacts it made, its
//! events and its execution records, for [`store::Store::commit_transition`].

use super::{iteration_of, status_of};
use crate::fault::ServiceError;
use hpom::Effect;
use serde_json::{Value, json};
use std::sync::Arc;
use store::{EventKind, IterationWrite, JsonText, NewEvent, SessionId, Transition};

/// The write of iteration `number`'s artifacts, leaving out (as `None`: the store keeps
/// what it has) those that the previous transition already wrote to that row with the same
/// value (`before`): a transition only writes what it made. Every artifact is written
/// when the previous transition had another iteration, or none, in progress.
fn iteration_write(
    number: i64,
    before: Option<&super::persist::InProgress<'_>>,
    coarse: Option<&Arc<hpom::expand::CoarsePlan>>,
    problem: Option<&Arc<hpom::construct::ProblemFiles>>,
    fine: Option<&Arc<hpom::solve::FinePlan>>,
    report: Option<&hpom::consistency::ConsistencyReport>,
) -> Option<IterationWrite> {
    use super::persist::same;
    let before = before.filter(|b| b.0 == number);
    fn written<T: PartialEq>(old: Option<&Arc<T>>, new: &Arc<T>) -> bool {
        old.is_some_and(|o| same(o, new))
    }
    let coarse = coarse.filter(|c| !before.is_some_and(|b| written(b.1, c)));
    let problem = problem.filter(|p| !before.is_some_and(|b| written(b.2, p)));
    let fine = fine.filter(|f| !before.is_some_and(|b| written(b.3, f)));
    if coarse.is_none() && problem.is_none() && fine.is_none() && report.is_none() {
        return None;
    }
    Some(IterationWrite {
        number,
        coarse_plan: coarse.and_then(|c| JsonText::of(c).ok()),
        domain_extended: problem.map(|p| p.extended_domain.clone()),
        problem_extended: problem.map(|p| p.extended_problem.clone()),
        domain_standard: problem.map(|p| p.standard_domain.clone()),
        problem_standard: problem.map(|p| p.standard_problem.clone()),
        planner_output: fine.and_then(|f| planner_output(f)),
        fine_plan: fine.and_then(|f| JsonText::of(f).ok()),
        report: report.and_then(|r| JsonText::of(r).ok()),
    })
}

/// The store write of one transition from `prev` (at `revision`) to `next`. The state is
/// stored once ([`super::persist`]): the history records this transition adds go to their
/// iteration rows, in the same transaction as the slim state that points to them.
pub fn transition_write(
    id: SessionId,
    revision: i64,
    prev: Option<&hpom::Session>,
    next: &hpom::Session,
    effects: &[Effect],
) -> Result<Transition, ServiceError> {
    let stored = super::persist::stored_state(next, prev)?;
    let before = prev.and_then(super::persist::in_progress);
    let mut iterations = Vec::new();
    let known = prev.map_or(0, |p| p.history.len());
    for (i, rec) in next.history.iter().enumerate().skip(known) {
        iterations.extend(iteration_write(
            i as i64 + 1,
            before.as_ref(),
            Some(&rec.coarse),
            rec.problem.as_ref(),
            rec.fine.as_ref(),
            rec.report.as_deref(),
        ));
    }
    if let Some((number, coarse, problem, fine)) = super::persist::in_progress(next) {
        iterations.extend(iteration_write(
            number,
            before.as_ref(),
            coarse,
            problem,
            fine,
            None,
        ));
    }
    let mut events = vec![NewEvent {
        kind: EventKind::Stage,
        data: json!({
            "stage": next.stage.name(),
            "status": status_of(next).as_str(),
            "revision": revision + 1,
            "iteration": iteration_of(next),
            "effects": serde_json::to_value(effects).unwrap_or(Value::Null),
        }),
    }];
    for (i, rec) in next.history.iter().enumerate().skip(known) {
        if rec.report.is_some() {
            events.push(NewEvent {
                kind: EventKind::ReportReady,
                data: json!({"iteration": i + 1, "consistent": rec.report.as_ref().map(|r| r.consistent)}),
            });
        }
    }
    // The execution loop's records this transition added, logged with it.
    let mut execution = Vec::new();
    let known_signoffs = prev.map_or(0, |p| p.signoffs.len());
    for so in next.signoffs.iter().skip(known_signoffs) {
        execution.push(store::ExecutionWrite {
            kind: store::ExecutionKind::Signoff,
            iteration: i64::from(so.iteration),
            sha256: Some(so.sha256.clone()),
            body: serde_json::to_value(so).unwrap_or(Value::Null),
        });
        events.push(NewEvent {
            kind: EventKind::SignedOff,
            data: json!({"iteration": so.iteration, "sha256": so.sha256, "by": so.by, "signed_at": so.signed_at}),
        });
    }
    let known_recs = prev.map_or(0, |p| p.reconciliations.len());
    for rec in next.reconciliations.iter().skip(known_recs) {
        execution.push(store::ExecutionWrite {
            kind: store::ExecutionKind::Telemetry,
            iteration: i64::from(rec.iteration),
            sha256: None,
            body: serde_json::to_value(rec).unwrap_or(Value::Null),
        });
        events.push(NewEvent {
            kind: EventKind::Reconciled,
            data: json!({"at": rec.at, "replanned": rec.replanned, "iteration": rec.iteration, "new_iteration": rec.new_iteration}),
        });
    }
    Ok(Transition {
        session: id,
        expected_revision: revision,
        stage: next.stage,
        status: status_of(next),
        iteration: iteration_of(next),
        summary: stored.summary,
        state: stored.text,
        iterand: stored.iterand,
        last_error: next
            .failure
            .as_ref()
            .map(|f| json!({"code": "stage_failed", "kind": f.kind(), "message": f.to_string()})),
        iterations,
        events,
        execution,
        lease: None,
        durable: durable(prev, next),
    })
}

fn planner_output(f: &hpom::solve::FinePlan) -> Option<JsonText> {
    #[derive(serde::Serialize)]
    struct Output<'a> {
        plan: &'a str,
        makespan: f64,
        validated: bool,
    }
    JsonText::of(&Output {
        plan: &f.plan,
        makespan: f.makespan,
        validated: f.validated,
    })
    .ok()
}

/// Whether the transition signs, accepts or takes a telemetry report: what must survive a
/// power cut ([`store::Transition::durable`]).
fn durable(prev: Option<&hpom::Session>, next: &hpom::Session) -> bool {
    let Some(prev) = prev else {
        return false;
    };
    next.signoffs.len() > prev.signoffs.len()
        || next.reconciliations.len() > prev.reconciliations.len()
        || (next.stage == hpom::Stage::Accepted && prev.stage != hpom::Stage::Accepted)
}
