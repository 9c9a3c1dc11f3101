//! One outside planner as a child process: start, watch, kill, read and judge its plans.

use crate::config::{ConfigError, ExitMeaning, Placeholders, PlanSource, PlannerSpec, Quirk};
use crate::{Limits, Member, Task, Verdict, check_plan_text};
use nix::sys::signal::{Signal, killpg};
use nix::unistd::Pid;
use std::io::Read;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// At most this much of a planner's standard output and error is kept (a runaway planner
/// must not fill the memory).
const KEEP: usize = 16 << 20;

/// A planner ready to start: its folder, input files and command.
pub(crate) struct Prepared<'s> {
    spec: &'s PlannerSpec,
    dir: PathBuf,
    argv: Vec<String>,
    /// Set when the folder or files could not be made: reported as its crash.
    setup_error: Option<String>,
}

/// The whole seconds a planner is told to stop by: the limit less 10 % (at most 1 s), so
/// that its last plan is written and read before the kill; at least 1.
fn told_timeout(limit: Duration) -> u64 {
    let margin = Duration::from_secs(1).min(limit.mul_f64(0.1));
    (limit.saturating_sub(margin).as_secs()).max(1)
}

pub(crate) fn prepare<'s>(
    spec: &'s PlannerSpec,
    task: &Task<'_>,
    root: &Path,
    limit: Duration,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Prepared<'s>, ConfigError> {
    let dir = root.join(&spec.name);
    let domain = dir.join("domain.pddl");
    let problem = dir.join("problem.pddl");
    let plan = dir.join("plan");
    let argv = crate::config::expand(
        spec,
        &Placeholders {
            domain: &domain,
            problem: &problem,
            plan: &plan,
            timeout: told_timeout(limit),
            dir: &dir,
        },
        env,
    )?;
    let setup_error = std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(&domain, task.domain_text))
        .and_then(|()| std::fs::write(&problem, task.problem_text))
        .err()
        .map(|e| format!("cannot write its input files in {}: {e}", dir.display()));
    Ok(Prepared {
        spec,
        dir,
        argv,
        setup_error,
    })
}

/// Reads a pipe to its end on a thread of its own; the result comes through the channel.
fn reader(mut r: impl Read + Send + 'static) -> mpsc::Receiver<Vec<u8>> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut kept = Vec::new();
        let mut buf = [0u8; 8192];
        loop {
            match r.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => {
                    let room = KEEP.saturating_sub(kept.len());
                    kept.extend_from_slice(&buf[..n.min(room)]);
                }
            }
        }
        let _ = tx.send(kept);
    });
    rx
}

/// What a reader got, waiting at most a second after the planner ended: a process that
/// left its group (`setsid`) may still hold the pipe open, and must not hang the run.
fn collected(rx: Option<mpsc::Receiver<Vec<u8>>>) -> Vec<u8> {
    rx.and_then(|rx| rx.recv_timeout(Duration::from_secs(1)).ok())
        .unwrap_or_default()
}

/// The last few lines of a planner's standard error, for crash reports.
fn tail(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let from = lines.len().saturating_sub(3);
    let t = lines[from..].join(" | ");
    if t.is_empty() {
        "nothing on standard error".into()
    } else {
        t
    }
}

/// The files in `dir` matching `pattern` (at most one `*`), ordered by the number in the
/// `*` part when there is one (`plan_2.SOL` before `plan_10.SOL`), then by name.
pub fn find_plan_files(dir: &Path, pattern: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let (prefix, suffix) = pattern.split_once('*').unwrap_or((pattern, ""));
    let exact = !pattern.contains('*');
    let mut found: Vec<(u64, String, PathBuf)> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let matches = if exact {
                name == pattern
            } else {
                name.len() >= prefix.len() + suffix.len()
                    && name.starts_with(prefix)
                    && name.ends_with(suffix)
            };
            if !matches || !e.path().is_file() {
                return None;
            }
            let middle = &name[prefix.len()..name.len() - suffix.len()];
            let n = middle.parse::<u64>().unwrap_or(u64::MAX);
            Some((n, name, e.path()))
        })
        .collect();
    found.sort();
    found.into_iter().map(|(_, _, p)| p).collect()
}

/// Applies the read-time fixes named in the planners file to a plan text; `None` when a
/// fix says the text is no plan at all.
pub fn apply_quirks(text: &str, quirks: &[Quirk]) -> Option<String> {
    let mut out = text.to_string();
    for q in quirks {
        match q {
            Quirk::NoSolutionText => {
                let mut lines = out
                    .lines()
                    .map(|l| l.split(';').next().unwrap_or("").trim())
                    .filter(|l| !l.is_empty());
                if lines.next() == Some("no solution") && lines.next().is_none() {
                    return None;
                }
            }
            Quirk::TrailingParen => {
                out = out
                    .lines()
                    .map(|l| {
                        let t = l.trim_end();
                        match t.strip_suffix(')') {
                            Some(s) if s.trim_end().ends_with(']') => s.to_string(),
                            _ => l.to_string(),
                        }
                    })
                    .collect::<Vec<_>>()
                    .join("\n");
                out.push('\n');
            }
        }
    }
    Some(out)
}

fn kill_group(pid: u32) {
    if let Ok(pid) = i32::try_from(pid) {
        // The group may already be gone: nothing to do then.
        let _ = killpg(Pid::from_raw(pid), Signal::SIGKILL);
    }
}

/// Runs one prepared planner to its end (or its kill) and judges what it left.
pub(crate) fn run(p: Prepared<'_>, task: &Task<'_>, limits: &Limits, start: Instant) -> Member {
    let mut member = Member {
        name: p.spec.name.clone(),
        verdict: Verdict::Timeout,
        plan: None,
        rejected: Vec::new(),
        exit_code: None,
        elapsed_seconds: 0.0,
    };
    let finish = |mut m: Member, v: Verdict| {
        m.verdict = v;
        m.elapsed_seconds = start.elapsed().as_secs_f64();
        m
    };
    let ran = match start_and_wait(&p, limits, start) {
        Ok(ran) => ran,
        Err(reason) => {
            let verdict = Verdict::Crashed {
                exit_code: None,
                reason,
            };
            return finish(member, verdict);
        }
    };
    if ran.cancelled {
        return finish(member, Verdict::Cancelled);
    }
    let code = ran.status.and_then(|s| s.code());
    member.exit_code = code;
    let texts = plan_texts(&p, &ran.stdout);
    match judge_plans(&mut member, &p, task, &texts) {
        Some(verdict) => finish(member, verdict),
        None if ran.killed => finish(member, Verdict::Timeout),
        None => {
            let verdict = exit_verdict(p.spec, ran.status, &ran.stderr);
            finish(member, verdict)
        }
    }
}

/// What became of the planner's process.
struct Ran {
    /// How it ended (`None`: its status could not be read).
    status: Option<std::process::ExitStatus>,
    /// Killed at the time limit.
    killed: bool,
    /// Killed because the run was cancelled.
    cancelled: bool,
    /// What it wrote (at most [`KEEP`] bytes of each).
    stdout: Vec<u8>,
    stderr: Vec<u8>,
}

/// Starts the planner in its own process group, waits for it up to the time limit (or the
/// cancel), kills the group, and collects its output; `Err` says why it did not start.
fn start_and_wait(p: &Prepared<'_>, limits: &Limits, start: Instant) -> Result<Ran, String> {
    if let Some(e) = &p.setup_error {
        return Err(e.clone());
    }
    let Some((program, args)) = p.argv.split_first() else {
        return Err("empty command".into());
    };
    let mut child = Command::new(program)
        .args(args)
        .current_dir(&p.dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        // Its own process group, so that a kill reaches whatever it starts.
        .process_group(0)
        .spawn()
        .map_err(|e| format!("cannot start '{program}': {e}"))?;
    let pid = child.id();
    let out = child.stdout.take().map(reader);
    let err = child.stderr.take().map(reader);
    let mut killed = false;
    let mut cancelled = false;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) => {}
            Err(_) => break None,
        }
        if limits.cancel.load(Ordering::Relaxed) {
            cancelled = true;
        } else if start.elapsed() < limits.timeout {
            std::thread::sleep(Duration::from_millis(10));
            continue;
        } else {
            killed = true;
        }
        kill_group(pid);
        break child.wait().ok();
    };
    // Whatever it left running in its group goes too.
    kill_group(pid);
    Ok(Ran {
        status,
        killed,
        cancelled,
        stdout: collected(out),
        stderr: collected(err),
    })
}

/// Every plan the planner left, in order, with where it came from.
fn plan_texts(p: &Prepared<'_>, stdout: &[u8]) -> Vec<(String, String)> {
    match p.spec.plan {
        PlanSource::Stdout => {
            let t = String::from_utf8_lossy(stdout).into_owned();
            if t.trim().is_empty() {
                Vec::new()
            } else {
                vec![("standard output".into(), t)]
            }
        }
        PlanSource::Files => find_plan_files(&p.dir, &p.spec.plan_files)
            .into_iter()
            .filter_map(|f| {
                let name = f.file_name()?.to_string_lossy().into_owned();
                let t = std::fs::read(&f).ok()?;
                let t = String::from_utf8_lossy(&t).into_owned();
                (!t.trim().is_empty()).then_some((name, t))
            })
            .collect(),
    }
}

/// Checks every plan text: the best valid one is the member's plan (`Valid`, with the
/// others' faults in `rejected`); without one, the first fault, or `None` when there was no
/// plan at all.
fn judge_plans(
    member: &mut Member,
    p: &Prepared<'_>,
    task: &Task<'_>,
    texts: &[(String, String)],
) -> Option<Verdict> {
    let maximize = crate::maximize(task.problem);
    let mut best: Option<(pddl::Plan, f64, f64)> = None;
    let mut first_fault: Option<Verdict> = None;
    for (name, text) in texts {
        let Some(text) = apply_quirks(text, &p.spec.quirks) else {
            continue;
        };
        match check_plan_text(task, &text) {
            Ok((plan, value, makespan)) => {
                let better = match &best {
                    None => true,
                    Some((_, b, _)) if maximize => value > *b,
                    Some((_, b, _)) => value < *b,
                };
                if better {
                    best = Some((plan, value, makespan));
                }
            }
            Err(v) => {
                member.rejected.push(format!("{name}: {}", v.summary()));
                first_fault.get_or_insert(v);
            }
        }
    }
    if let Some((plan, value, makespan)) = best {
        member.plan = Some(plan);
        return Some(Verdict::Valid { value, makespan });
    }
    member.rejected.clear();
    first_fault
}

/// The verdict on a planner that left no plan and was not killed: what its exit code means
/// in the planners file, else a crash with the tail of its standard error.
fn exit_verdict(
    spec: &PlannerSpec,
    status: Option<std::process::ExitStatus>,
    stderr: &[u8],
) -> Verdict {
    let code = status.and_then(|s| s.code());
    match (code, code.and_then(|c| spec.meaning(c))) {
        (_, Some(ExitMeaning::Solved)) => Verdict::Malformed {
            reason: format!(
                "exit code {} says solved, but it left no plan ({})",
                code.unwrap_or_default(),
                match spec.plan {
                    PlanSource::Stdout => "standard output is empty".to_string(),
                    PlanSource::Files => format!("no file '{}'", spec.plan_files),
                }
            ),
        },
        (_, Some(ExitMeaning::Unsolvable)) => Verdict::Unsolvable {
            reason: format!("its exit code {} says so", code.unwrap_or_default()),
        },
        (_, Some(ExitMeaning::Timeout)) => Verdict::NoPlan {
            reason: format!(
                "it stopped at its own limit (exit code {})",
                code.unwrap_or_default()
            ),
        },
        (_, Some(ExitMeaning::NoPlan)) => Verdict::NoPlan {
            reason: format!("exit code {}: {}", code.unwrap_or_default(), tail(stderr)),
        },
        (Some(c), _) => Verdict::Crashed {
            exit_code: Some(c),
            reason: tail(stderr),
        },
        (None, _) => Verdict::Crashed {
            exit_code: None,
            reason: match status.and_then(|s| s.signal()) {
                Some(sig) => format!("killed by signal {sig}; {}", tail(stderr)),
                None => "its exit status could not be read".into(),
            },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_files_come_in_numeric_order() {
        let d = tempfile::tempdir().unwrap();
        for n in ["plan_10.SOL", "plan_2.SOL", "plan_1.SOL", "plan", "other"] {
            std::fs::write(d.path().join(n), "x").unwrap();
        }
        let names: Vec<String> = find_plan_files(d.path(), "plan_*.SOL")
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["plan_1.SOL", "plan_2.SOL", "plan_10.SOL"]);
        assert_eq!(find_plan_files(d.path(), "plan").len(), 1);
    }

    #[test]
    fn the_trailing_paren_fix_touches_only_that() {
        let t = "; MakeSpan 86.00\n0.0002:   (PERCEIVE YUTU2 S1) [30.0000])\n1: (a (b)) [2]\n";
        assert_eq!(
            apply_quirks(t, &[Quirk::TrailingParen]).unwrap(),
            "; MakeSpan 86.00\n0.0002:   (PERCEIVE YUTU2 S1) [30.0000]\n1: (a (b)) [2]\n"
        );
        assert_eq!(apply_quirks(t, &[]).unwrap(), t);
        let none = "\n; Version LPG-td-1.4\n; NrActions 0\n\n\nno solution";
        assert_eq!(apply_quirks(none, &[Quirk::NoSolutionText]), None);
        assert!(apply_quirks(t, &[Quirk::NoSolutionText]).is_some());
    }

    #[test]
    fn the_told_timeout_leaves_a_margin() {
        assert_eq!(told_timeout(Duration::from_secs(10)), 9);
        assert_eq!(told_timeout(Duration::from_secs(3)), 2);
        assert_eq!(told_timeout(Duration::from_millis(500)), 1);
    }
}
