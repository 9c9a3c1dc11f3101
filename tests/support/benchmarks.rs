//! Where the shared IPC benchmarks are, for the tests that read them in place: the folder
//! `HPOM_BENCHMARKS` names, else `../shared/benchmarks` beside the repository. A clone
//! without them skips those tests, saying so.

use std::path::PathBuf;

/// The benchmarks folder, or `None` (after saying why on stderr) when it is absent.
pub fn root() -> Option<PathBuf> {
    let root = std::env::var_os("HPOM_BENCHMARKS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../../shared/benchmarks"
            ))
        });
    if root.is_dir() {
        Some(root)
    } else {
        eprintln!(
            "skipping: no benchmarks at {} (set HPOM_BENCHMARKS)",
            root.display()
        );
        None
    }
}
