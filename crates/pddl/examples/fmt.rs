//! Prints a PDDL file in canonical form: `cargo run -p pddl --example fmt FILE`.
fn main() {
    let Some(path) = std::env::args().nth(1) else {
        return;
    };
    let Ok(text) = std::fs::read_to_string(&path) else {
        return;
    };
    match pddl::parse_any(&text) {
        Ok(pddl::PddlFile::Domain(d)) => print!("{}", pddl::print_domain(&d)),
        Ok(pddl::PddlFile::Problem(p)) => print!("{}", pddl::print_problem(&p)),
        Err(e) => eprint!("{}", e.render(&path, &text)),
    }
}
