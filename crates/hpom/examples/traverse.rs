//! Prints a generated traverse over daily windows ([`hpom::scenario::traverse_windows`]) as a
//! scenario file for the CE-4 library: `cargo run -p hpom --example traverse -- PAIRS WINDOWS`
//! (`WINDOWS` 0: one long window without brackets, [`hpom::scenario::traverse`]).

fn main() -> std::process::ExitCode {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let [pairs, windows] = args[..] else {
        eprintln!(
            "usage: traverse PAIRS WINDOWS   (numbers of perception/move pairs and of windows)"
        );
        return std::process::ExitCode::from(2);
    };
    // 0 windows: one long window without brackets (`hpom::scenario::traverse`).
    let sc = if windows == 0 {
        hpom::scenario::traverse(2 * pairs)
    } else {
        hpom::scenario::traverse_windows(pairs, windows)
    };
    match serde_json::to_string_pretty(&sc) {
        Ok(text) => {
            println!("{text}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::ExitCode::from(1)
        }
    }
}
