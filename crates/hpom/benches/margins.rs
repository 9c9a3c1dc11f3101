//! Times the margins of the CE-4 fine plan: 10,000 samples at spread 1 (issue 13 part 2):
//! `cargo bench -p hpom --bench margins`.

#![allow(clippy::unwrap_used, missing_docs)]

use hpom::margins::{MarginsOptions, margins};
use std::path::Path;
use std::time::Instant;

fn main() {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/scenarios/ce4-yutu2");
    let sc_text = std::fs::read_to_string(d.join("scenario.json")).unwrap();
    let sc = hpom::parse_scenario(&sc_text).unwrap();
    let lib_text = std::fs::read_to_string(d.join(&sc.library)).unwrap();
    let registry = hpom::Registry::builtin();
    let (lib, sc) = hpom::load(&lib_text, &sc_text, &registry).unwrap();
    let session = hpom::run_with_budget(&lib, &sc, &registry).unwrap();
    let job = hpom::expand::job_of(&lib.library, &sc);
    let fine = session.round.fine().unwrap().clone();
    let options = MarginsOptions::default();
    let mut best = f64::INFINITY;
    let mut p = 0.0;
    for _ in 0..20 {
        let t = Instant::now();
        let m = margins(&lib.library, &job, &fine, &options).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        p = m.p_success;
    }
    println!(
        "margins of CE-4 ({} behaviors): {} samples, best of 20: {:.2} ms (p_success {p})",
        fine.behaviors.len(),
        options.samples,
        best * 1000.0
    );
}
