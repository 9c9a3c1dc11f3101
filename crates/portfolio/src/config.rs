//! The planners file (`planners.toml`): which outside planners exist and how to run them.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The name of hpom's own planner in a portfolio; no outside planner may take it.
pub const OURS: &str = "hpom";

/// A fault in the planners file or in a planner's entry.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{path}: cannot read the planners file: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not TOML of the documented form (the message has line and column).
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The TOML reader's message, with line and column.
        message: String,
    },
    /// An entry is not usable.
    #[error("{path}: planner '{planner}': {message}")]
    Entry {
        /// The file.
        path: PathBuf,
        /// The entry's name.
        planner: String,
        /// What is wrong.
        message: String,
    },
    /// A name asked for is neither `hpom` nor in the file.
    #[error("unknown planner '{name}' (known: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// `hpom` and the file's names.
        known: String,
    },
    /// A command refers to an environment variable that is not set.
    #[error(
        "planner '{planner}': environment variable {variable} is not set (its command needs it)"
    )]
    UnsetVariable {
        /// The entry's name.
        planner: String,
        /// The variable.
        variable: String,
    },
}

/// Where a planner leaves its plans.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlanSource {
    /// Standard output is the plan.
    Stdout,
    /// Files in the planner's working folder that match `plan_files`.
    Files,
}

/// What an exit code of a planner means.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExitMeaning {
    /// It found a plan (which must then be there and validate).
    Solved,
    /// It proved that no plan exists.
    Unsolvable,
    /// It stopped at its time or memory limit without a plan.
    Timeout,
    /// It gave up without a plan and without a proof (e.g. unsupported input).
    NoPlan,
    /// It failed.
    Error,
}

/// Read-time fixes for a planner's known deviations from the IPC plan format; each is named
/// for what it repairs, so a plan is never silently rewritten.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Quirk {
    /// A `)` after the `[duration]` at the end of a line (LPG-td 1.4 writes
    /// `0.0002:   (PERCEIVE YUTU2 S1) [30.0000])`): dropped.
    TrailingParen,
    /// A file whose only line besides `;` comments is `no solution` is no plan, not a
    /// malformed one (LPG-td writes it when the goals cannot be reached).
    NoSolutionText,
}

/// One outside planner, as written in the file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    /// The name used with `--planner` and `--portfolio`.
    pub name: String,
    /// The program and its arguments, one string each (no shell). Placeholders: `{domain}`,
    /// `{problem}` (the files, written by hpom into the run's folder), `{plan}` (a path in
    /// that folder for the planner's output), `{timeout}` (whole seconds the planner should
    /// stop by: the limit less a margin for reading and validating, at least 1), `{dir}`
    /// (the folder). `${NAME}` is the environment variable NAME (an error when unset).
    pub command: Vec<String>,
    /// Where the plans are (default `stdout`).
    #[serde(default = "default_source")]
    pub plan: PlanSource,
    /// With `plan = "files"`: the plan files' name in the run's folder, with at most one
    /// `*` (e.g. `plan_*.SOL` for LPG-td's numbered anytime plans, `plan.*` for Kairos');
    /// every match is read and validated, the best valid one counts. Default `plan`.
    #[serde(default = "default_files")]
    pub plan_files: String,
    /// Exit codes and what they mean (`"0" = "solved"`); an exit code not listed, or a
    /// death by signal, is a crash.
    #[serde(default)]
    pub exit_codes: BTreeMap<String, ExitMeaning>,
    /// Read-time fixes of known format deviations.
    #[serde(default)]
    pub quirks: Vec<Quirk>,
}

fn default_source() -> PlanSource {
    PlanSource::Stdout
}

fn default_files() -> String {
    "plan".into()
}

impl PlannerSpec {
    /// The meaning of exit code `code`, if the file gives one.
    pub fn meaning(&self, code: i32) -> Option<ExitMeaning> {
        self.exit_codes.get(&code.to_string()).copied()
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileForm {
    #[serde(default)]
    planner: Vec<PlannerSpec>,
}

/// The planners of one file, in file order.
#[derive(Clone, Debug, Default)]
pub struct PlannersFile {
    /// Where it was read from (for messages).
    pub path: PathBuf,
    /// The entries.
    pub planners: Vec<PlannerSpec>,
}

impl PlannersFile {
    /// Reads and checks a planners file.
    pub fn load(path: &Path) -> Result<PlannersFile, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Parses and checks the text of a planners file; `path` is for messages.
    pub fn parse(path: &Path, text: &str) -> Result<PlannersFile, ConfigError> {
        let form: FileForm = toml::from_str(text).map_err(|e| ConfigError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let entry = |planner: &str, message: String| ConfigError::Entry {
            path: path.to_path_buf(),
            planner: planner.to_string(),
            message,
        };
        let mut seen = Vec::new();
        for p in &form.planner {
            if p.name.is_empty() || p.name.contains(',') || p.name.contains(char::is_whitespace) {
                return Err(entry(
                    &p.name,
                    "a name is non-empty, without commas or spaces".into(),
                ));
            }
            if p.name == OURS {
                return Err(entry(
                    &p.name,
                    format!("'{OURS}' is hpom's own planner and cannot be redefined"),
                ));
            }
            if seen.contains(&p.name) {
                return Err(entry(&p.name, "defined twice".into()));
            }
            seen.push(p.name.clone());
            if p.command.is_empty() {
                return Err(entry(&p.name, "the command is empty".into()));
            }
            if p.plan_files.matches('*').count() > 1
                || p.plan_files.contains('/')
                || p.plan_files.is_empty()
            {
                return Err(entry(
                    &p.name,
                    format!(
                        "plan_files must be a file name with at most one '*', found '{}'",
                        p.plan_files
                    ),
                ));
            }
            for code in p.exit_codes.keys() {
                if code.parse::<i32>().is_err() {
                    return Err(entry(
                        &p.name,
                        format!("exit code '{code}' is not an integer"),
                    ));
                }
            }
        }
        Ok(PlannersFile {
            path: path.to_path_buf(),
            planners: form.planner,
        })
    }

    /// The entry called `name`.
    pub fn get(&self, name: &str) -> Option<&PlannerSpec> {
        self.planners.iter().find(|p| p.name == name)
    }

    /// Checks that every name is `hpom` or an entry of the file.
    pub fn check_names(&self, names: &[String]) -> Result<(), ConfigError> {
        for n in names {
            if n != OURS && self.get(n).is_none() {
                let mut known = vec![OURS.to_string()];
                known.extend(self.planners.iter().map(|p| p.name.clone()));
                return Err(ConfigError::Unknown {
                    name: n.clone(),
                    known: known.join(", "),
                });
            }
        }
        Ok(())
    }
}

/// The values of a command's placeholders.
pub struct Placeholders<'a> {
    /// `{domain}`.
    pub domain: &'a Path,
    /// `{problem}`.
    pub problem: &'a Path,
    /// `{plan}`.
    pub plan: &'a Path,
    /// `{timeout}`, whole seconds.
    pub timeout: u64,
    /// `{dir}`.
    pub dir: &'a Path,
}

/// The command of `spec` with its placeholders and `${VAR}` references filled in; `env`
/// looks a variable up.
pub fn expand(
    spec: &PlannerSpec,
    values: &Placeholders<'_>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Vec<String>, ConfigError> {
    spec.command
        .iter()
        .map(|arg| {
            let mut out = String::new();
            let mut rest = arg.as_str();
            while let Some(i) = rest.find("${") {
                out.push_str(&rest[..i]);
                let after = &rest[i + 2..];
                let Some(end) = after.find('}') else {
                    out.push_str(&rest[i..]);
                    rest = "";
                    break;
                };
                let var = &after[..end];
                let value = env(var).ok_or_else(|| ConfigError::UnsetVariable {
                    planner: spec.name.clone(),
                    variable: var.to_string(),
                })?;
                out.push_str(&value);
                rest = &after[end + 1..];
            }
            out.push_str(rest);
            Ok(out
                .replace("{domain}", &values.domain.to_string_lossy())
                .replace("{problem}", &values.problem.to_string_lossy())
                .replace("{plan}", &values.plan.to_string_lossy())
                .replace("{timeout}", &values.timeout.to_string())
                .replace("{dir}", &values.dir.to_string_lossy()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
[[planner]]
name = "fake"
command = ["${FAKE_HOME}/bin/fake", "{domain}", "{problem}", "--out={plan}", "-t", "{timeout}"]
plan = "files"
plan_files = "plan_*.SOL"
exit_codes = { "0" = "solved", "10" = "unsolvable" }
quirks = ["trailing-paren"]
"#;

    #[test]
    fn reads_an_entry_and_fills_its_command() {
        let f = PlannersFile::parse(Path::new("p.toml"), FILE).unwrap();
        let p = f.get("fake").unwrap();
        assert_eq!(p.plan, PlanSource::Files);
        assert_eq!(p.meaning(10), Some(ExitMeaning::Unsolvable));
        assert_eq!(p.meaning(3), None);
        let values = Placeholders {
            domain: Path::new("/r/domain.pddl"),
            problem: Path::new("/r/problem.pddl"),
            plan: Path::new("/r/plan"),
            timeout: 9,
            dir: Path::new("/r"),
        };
        let env = |v: &str| (v == "FAKE_HOME").then(|| "/opt".to_string());
        let argv = expand(p, &values, &env).unwrap();
        assert_eq!(
            argv,
            [
                "/opt/bin/fake",
                "/r/domain.pddl",
                "/r/problem.pddl",
                "--out=/r/plan",
                "-t",
                "9"
            ]
        );
        let e = expand(p, &values, &|_| None).unwrap_err().to_string();
        assert!(e.contains("FAKE_HOME is not set"), "{e}");
        assert!(f.check_names(&["hpom".into(), "fake".into()]).is_ok());
        let e = f.check_names(&["lpg".into()]).unwrap_err().to_string();
        assert_eq!(e, "unknown planner 'lpg' (known: hpom, fake)");
    }

    #[test]
    fn refuses_bad_files_with_their_place() {
        let e = PlannersFile::parse(Path::new("p.toml"), "[[planner]]\nname = \"x\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("p.toml: ") && e.contains("command"), "{e}");
        let e = PlannersFile::parse(
            Path::new("p.toml"),
            "[[planner]]\nname = \"hpom\"\ncommand = [\"x\"]\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("cannot be redefined"), "{e}");
        let e = PlannersFile::parse(
            Path::new("p.toml"),
            "[[planner]]\nname = \"x\"\ncommand = [\"x\"]\nexit_codes = { \"0\" = \"fine\" }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("line 4"), "{e}");
    }
}
