//! Agreement with VAL on the corpus in `tests/corpus/manifest.tsv`: plans found by planners
//! on the IPC temporal benchmarks, and systematic mutations of them, each with the verdict
//! (and value) VAL's `Validate -t 0.001` gave.
//!
//! The benchmark domains and problems are read from `$HPOM_BENCHMARKS`, or else from
//! `shared/benchmarks` beside the workspace; without them (or without the manifest) the test
//! prints why and passes.

use std::path::{Path, PathBuf};

/// Entries where we deliberately disagree with VAL: `(plan path, reason)`. Empty: every
/// corpus entry agrees.
const KNOWN_DIFFERENCES: &[(&str, &str)] = &[];

fn benchmarks() -> PathBuf {
    match std::env::var_os("HPOM_BENCHMARKS") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/benchmarks"
        )),
    }
}

fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
}

#[test]
fn agrees_with_val_on_the_corpus() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let manifest = corpus.join("manifest.tsv");
    let root = benchmarks();
    let Ok(text) = std::fs::read_to_string(&manifest) else {
        println!("skipped: no corpus manifest at {}", manifest.display());
        return;
    };
    if !root.is_dir() {
        println!(
            "skipped: no benchmarks at {} (set HPOM_BENCHMARKS)",
            root.display()
        );
        return;
    }
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split('\t').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(c_set), Some(c_dom), Some(c_prob), Some(c_plan), Some(c_verdict), Some(c_value)) = (
        col("set"),
        col("domain"),
        col("problem"),
        col("plan"),
        col("verdict"),
        col("value"),
    ) else {
        panic!("manifest header lacks set/domain/problem/plan/verdict/value: {header:?}");
    };
    let c_reason = col("reason");

    let mut cache: std::collections::HashMap<PathBuf, pddl::Domain> = Default::default();
    let mut disagreements = Vec::new();
    let mut agreed = 0usize;
    let mut total = 0usize;
    let mut by_verdict: std::collections::BTreeMap<String, usize> = Default::default();
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split('\t').collect();
        let get = |c: usize| f.get(c).copied().unwrap_or("");
        let (set, dom, prob, plan_rel, verdict) = (
            get(c_set),
            get(c_dom),
            get(c_prob),
            get(c_plan),
            get(c_verdict),
        );
        total += 1;
        *by_verdict.entry(verdict.to_string()).or_default() += 1;
        let folder = root.join(set);
        let dom_path = folder.join(dom);
        let domain = match cache.get(&dom_path) {
            Some(d) => d.clone(),
            None => {
                let t = read(&dom_path).unwrap_or_else(|e| panic!("{e}"));
                let d = pddl::parse_domain(&t).unwrap_or_else(|e| {
                    panic!("{}", e.render(&dom_path.display().to_string(), &t))
                });
                cache.insert(dom_path.clone(), d.clone());
                d
            }
        };
        let prob_path = folder.join(prob);
        let pt = read(&prob_path).unwrap_or_else(|e| panic!("{e}"));
        let problem = pddl::parse_problem(&pt)
            .unwrap_or_else(|e| panic!("{}", e.render(&prob_path.display().to_string(), &pt)));
        let plan_path = corpus.join(plan_rel);
        let plan_text = read(&plan_path).unwrap_or_else(|e| panic!("{e}"));
        // A plan our reader refuses counts as "not valid" (VAL: bad plan description).
        let (ours_valid, ours_value, ours_why) = match pddl::parse_plan(&plan_text) {
            Err(e) => (false, None, format!("plan does not parse: {e}")),
            Ok(plan) => {
                let r = validate::validate(&domain, &problem, &plan, &validate::Options::default());
                (r.valid, r.value, r.to_string())
            }
        };
        let val_valid = verdict == "valid";
        let mut ok = ours_valid == val_valid;
        let mut note = String::new();
        if ok && val_valid {
            let want: Option<f64> = get(c_value).trim().parse().ok();
            match (want, ours_value) {
                (Some(w), Some(v)) if (w - v).abs() <= 1e-6 * w.abs().max(1.0) => {}
                (None, _) => {}
                (w, v) => {
                    ok = false;
                    note = format!("value: VAL {w:?}, ours {v:?}");
                }
            }
        }
        if ok {
            agreed += 1;
        } else if let Some((_, why)) = KNOWN_DIFFERENCES.iter().find(|(p, _)| *p == plan_rel) {
            println!("known difference {plan_rel}: {why}");
            agreed += 1;
        } else {
            let val_reason = c_reason.map(get).unwrap_or("");
            disagreements.push(format!(
                "{plan_rel}: VAL {verdict} ({val_reason}); ours {ours_why} {note}"
            ));
        }
    }
    println!("corpus: {agreed}/{total} agree with VAL ({by_verdict:?})");
    assert!(
        disagreements.is_empty(),
        "{} of {total} disagree with VAL:\n{}",
        disagreements.len(),
        disagreements.join("\n")
    );
}

/// One [`validate::Validator`] per problem, validating every corpus plan of that problem in
/// turn (so later plans reuse what earlier ones grounded, failures included), reports
/// exactly what a fresh validation of each plan reports.
#[test]
fn one_validator_per_problem_reports_as_fresh_validations() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let root = benchmarks();
    let Ok(text) = std::fs::read_to_string(corpus.join("manifest.tsv")) else {
        println!("skipped: no corpus manifest");
        return;
    };
    if !root.is_dir() {
        println!("skipped: no benchmarks at {}", root.display());
        return;
    }
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split('\t').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (c_set, c_dom, c_prob, c_plan) = (col("set"), col("domain"), col("problem"), col("plan"));
    let mut groups: std::collections::BTreeMap<(PathBuf, PathBuf), Vec<pddl::Plan>> =
        Default::default();
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split('\t').collect();
        let folder = root.join(f[c_set]);
        let Ok(plan) = pddl::parse_plan(&read(&corpus.join(f[c_plan])).unwrap()) else {
            continue;
        };
        groups
            .entry((folder.join(f[c_dom]), folder.join(f[c_prob])))
            .or_default()
            .push(plan);
    }
    let options = validate::Options::default();
    let (mut plans, mut invalid) = (0, 0);
    for ((dom, prob), group) in &groups {
        let domain = pddl::parse_domain(&read(dom).unwrap()).unwrap();
        let problem = pddl::parse_problem(&read(prob).unwrap()).unwrap();
        let mut one = validate::Validator::new(&domain, &problem, &options);
        // Twice through: the second pass has every step grounded already.
        for plan in group.iter().chain(group) {
            let fresh = validate::validate(&domain, &problem, plan, &options);
            assert_eq!(one.validate(plan), fresh, "{}", prob.display());
            plans += 1;
            invalid += usize::from(!fresh.valid);
        }
    }
    println!(
        "{plans} validations on {} validators ({invalid} invalid) as fresh ones",
        groups.len()
    );
    assert!(invalid > 0 && invalid < plans);
}
