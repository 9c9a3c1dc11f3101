//! Reading input files, with faults rendered as `file:line:column: message`.

use std::path::Path;

/// A source file read into memory.
pub struct Source {
    /// The path as the user gave it (used in messages).
    pub name: String,
    /// The whole text.
    pub text: String,
}

/// Reads `path` as UTF-8 text, or says why it cannot (as `file:line:column: message` for
/// bytes that are not UTF-8).
pub fn read(path: &Path) -> Result<Source, String> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("{name}: cannot read: {e}"))?;
    match String::from_utf8(bytes) {
        Ok(text) => Ok(Source { name, text }),
        Err(e) => {
            let good = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            let prefix = String::from_utf8_lossy(&bytes[..good]);
            let lc =
                pddl::LineIndex::new(&prefix).line_col(u32::try_from(good).unwrap_or(u32::MAX));
            Err(format!(
                "{name}:{}:{}: expected UTF-8 text, found an invalid byte",
                lc.line, lc.column
            ))
        }
    }
}

/// Parses a `--timeout`: a finite, positive number of seconds (clap reports anything else
/// as a usage error, exit 2).
pub fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        _ => Err(format!("must be a positive number of seconds, found {s}")),
    }
}

/// Reads the scenario's terrain rasters (`map.terrain`, files relative to `dir`, the
/// scenario's folder) into its map, or says which one is wrong and why.
pub fn attach_terrain(
    compiled: &hpom::Compiled,
    scenario: &mut hpom::Scenario,
    dir: &Path,
    scenario_name: &str,
) -> Result<(), String> {
    let mut read = |name: &str| {
        let path = dir.join(name);
        std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))
    };
    let limits = terrain::DecodeLimits::default();
    hpom::terrain::attach(compiled, scenario, &mut read, &limits)
        .map_err(|e| format!("{scenario_name}: {e}"))
}
