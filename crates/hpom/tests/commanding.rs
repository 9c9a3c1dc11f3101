//! The command dictionary and the uplink packages (issue 27): dictionary faults are
//! stage-7 findings, never crashes; the packer keeps its rules over random days (checked by
//! code of this file, which shares nothing with the packer); the CE-4 day's packages; every
//! exported SeqJSON file valid against the published schema (`HPOM_SEQJSON_SCHEMA`).

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use hpom::Registry;
use hpom::uplink::{Packing, UplinkCommand, UplinkRules, UplinkWindow, pack};
use proptest::prelude::*;
use serde_json::{Value as Json, json};

fn scenario() -> Json {
    serde_json::from_str(&std::fs::read_to_string(common::dir().join("scenario.json")).unwrap())
        .unwrap()
}

/// Runs the CE-4 scenario over a changed library.
fn run_with(library: &Json) -> hpom::RunOutput {
    let registry = Registry::builtin();
    let (lib, sc) = hpom::load(&library.to_string(), &scenario().to_string(), &registry)
        .unwrap_or_else(|e| panic!("{e}"));
    let session = hpom::run_with_budget(&lib, &sc, &registry).unwrap();
    let job = hpom::expand::job_of(&lib.library, &sc);
    hpom::output(&job, &session)
}

fn command_mut<'a>(lib: &'a mut Json, instruction: &str) -> &'a mut Json {
    lib["dictionary"]["commands"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .find(|c| c["instruction"] == instruction)
        .unwrap()
}

fn errors(out: &hpom::RunOutput) -> Vec<&hpom::consistency::ReportItem> {
    out.report
        .iter()
        .filter(|i| i.severity == hpom::consistency::Severity::Error)
        .collect()
}

#[test]
fn an_argument_out_of_range_is_a_finding() {
    let mut lib = common::library_json();
    command_mut(&mut lib, "nav_camera_photo")["args"][1]["range"] = json!([-30, 30]);
    let out = run_with(&lib);
    assert_eq!(out.outcome, hpom::Stage::AwaitingRevision);
    assert!(out.commands_sha256.is_none());
    let e = errors(&out);
    let hit = e
        .iter()
        .find(|i| i.field == "pan_deg" && i.instruction.as_deref() == Some("nav_camera_photo"))
        .unwrap_or_else(|| panic!("{e:?}"));
    assert_eq!(hit.behavior_id, "b02");
    assert!(!hit.fixable);
    for part in [
        "b02 'perceive'",
        "pan_deg",
        "-45",
        "[-30, 30]",
        "YT2_NCAM_IMG",
    ] {
        assert!(hit.message.contains(part), "{part}: {}", hit.message);
    }
}

#[test]
fn an_unknown_enum_and_a_wrong_type_are_findings() {
    let mut lib = common::library_json();
    command_mut(&mut lib, "nav_camera_photo")["args"][0]["values"] = json!(["formal", "burst"]);
    // `relay` of relay_link_setup is text: commanded as a float it is of the wrong type.
    lib["dictionary"]["ground_only"] = json!(["status_telemetry", "relay_link_release"]);
    lib["dictionary"]["commands"].as_array_mut().unwrap().push(json!({
        "instruction": "relay_link_setup", "stem": "YT2_LINK", "bytes": 12,
        "args": [{"name": "rate_kbps", "type": "float", "range": [0, 100], "decimals": 0, "bytes": 2}]
    }));
    let out = run_with(&lib);
    assert_eq!(out.outcome, hpom::Stage::AwaitingRevision);
    let e = errors(&out);
    let enum_hit = e
        .iter()
        .find(|i| i.field == "mode")
        .unwrap_or_else(|| panic!("{e:?}"));
    assert!(enum_hit.message.contains("'trial'"), "{}", enum_hit.message);
    assert!(
        enum_hit.message.contains("formal, burst"),
        "{}",
        enum_hit.message
    );
    let range_hit = e
        .iter()
        .find(|i| i.field == "rate_kbps" && i.behavior_id == "b01")
        .unwrap_or_else(|| panic!("{e:?}"));
    assert!(range_hit.message.contains("512"), "{}", range_hit.message);
}

#[test]
fn a_missing_command_is_a_finding() {
    let mut lib = common::library_json();
    lib["dictionary"]["commands"]
        .as_array_mut()
        .unwrap()
        .retain(|c| c["instruction"] != "hazcam_photo");
    let out = run_with(&lib);
    assert_eq!(out.outcome, hpom::Stage::AwaitingRevision);
    let e = errors(&out);
    let hit = e
        .iter()
        .find(|i| i.field == "command")
        .unwrap_or_else(|| panic!("{e:?}"));
    assert_eq!(hit.instruction.as_deref(), Some("hazcam_photo"));
    assert!(hit.suggestion.contains("ground_only"), "{}", hit.suggestion);
}

#[test]
fn no_lead_time_is_a_finding_with_a_suggestion() {
    let mut lib = common::library_json();
    // The first rover command comes 310 s after window 0 opens.
    lib["dictionary"]["lead_s"] = json!(400);
    let out = run_with(&lib);
    assert_eq!(out.outcome, hpom::Stage::AwaitingRevision);
    let e = errors(&out);
    let hit = e
        .iter()
        .find(|i| i.field == "uplink")
        .unwrap_or_else(|| panic!("{e:?}"));
    assert!(
        hit.message.contains("cannot be uplinked in time"),
        "{}",
        hit.message
    );
    assert!(
        hit.suggestion.contains("start the day later"),
        "{}",
        hit.suggestion
    );
}

#[test]
fn library_faults_of_the_dictionary_have_pointers() {
    let mut lib = common::library_json();
    command_mut(&mut lib, "mast_pointing")["args"][0]["name"] = json!("yaw");
    command_mut(&mut lib, "blind_drive")["args"][0]["range"] = json!([10, -10]);
    lib["dictionary"]["commands"]
        .as_array_mut()
        .unwrap()
        .push(json!({"instruction": "ground_wait", "stem": "YT2_WAIT", "bytes": 4}));
    let text = lib.to_string();
    let parsed = hpom::parse_library(&text).unwrap();
    let issues = hpom::check_library(&parsed, &Registry::builtin()).unwrap_err();
    let pointers: Vec<&str> = issues.0.iter().map(|i| i.pointer.as_str()).collect();
    for p in [
        "/dictionary/commands/0/args/0/name",
        "/dictionary/commands/5/args/0/range",
        "/dictionary/commands/10/instruction",
    ] {
        assert!(pointers.contains(&p), "{p} not in {issues}");
    }
}

#[test]
fn a_library_without_a_dictionary_commands_as_before() {
    let mut lib = common::library_json();
    lib.as_object_mut().unwrap().remove("dictionary");
    let out = run_with(&lib);
    assert_eq!(out.outcome, hpom::Stage::Accepted);
    assert!(out.uplink.is_empty());
    let csv = hpom::run::commands_csv(&out.commands);
    assert!(csv.starts_with("seq,start,end,behavior_id,name,params\n"));
    // Every instruction is a row, the ground's too, as before the dictionary.
    assert_eq!(out.commands.len(), out.instructions.len());
}

/// The CE-4 day's packages, checked from the output alone.
#[test]
fn ce4_packages() {
    let (out, _) = common::run_json(&scenario());
    assert_eq!(out.outcome, hpom::Stage::Accepted);
    let windows: Vec<usize> = out.uplink.iter().map(|p| p.window).collect();
    assert_eq!(windows, [0, 0, 0, 1]);
    let mut seen = Vec::new();
    for p in &out.uplink {
        assert!(p.bytes <= 512, "{p:?}");
        let first = &out.commands[p.commands[0] - 1];
        assert!(
            common::secs(&p.uplink_end) + 60.0 <= common::secs(&first.start) + 1e-3,
            "{p:?}"
        );
        let own: Vec<_> = p
            .commands
            .iter()
            .map(|s| out.commands[s - 1].clone())
            .collect();
        assert_eq!(
            p.sha256,
            hpom::run::sha256_hex(hpom::run::commands_csv(&own).as_bytes())
        );
        seen.extend(p.commands.iter().copied());
    }
    let all: Vec<usize> = (1..=out.commands.len()).collect();
    assert_eq!(seen, all);
    // Formatted by the dictionary: pan to 2 places, enums by name, no ground instruction.
    let csv = hpom::run::commands_csv(&out.commands);
    assert!(csv.starts_with("seq,start,end,behavior_id,name,params,stem,bytes,package,window\n"));
    assert!(
        csv.contains("\"{\"\"mode\"\":\"\"trial\"\",\"\"pan_deg\"\":0.00,"),
        "{csv}"
    );
    assert!(!csv.contains("ground_wait") && !csv.contains("sun_check"));
    assert_eq!(
        out.commands_sha256.as_deref(),
        Some(hpom::run::sha256_hex(csv.as_bytes()).as_str())
    );
}

/// Every SeqJSON file of the CE-4 day validates against the published schema, when
/// `HPOM_SEQJSON_SCHEMA` names it (`.ci/run` installs PyPI's `seq-json-schema`).
#[test]
fn ce4_seqjson_validates_against_the_published_schema() {
    let (out, _) = common::run_json(&scenario());
    let mut docs: Vec<Json> = out
        .uplink
        .iter()
        .map(|p| hpom::seqjson::package_sequence("ce4", &out, p))
        .collect();
    docs.push(hpom::seqjson::day_sequence("ce4", &out));
    assert_eq!(docs[0]["steps"][0]["time"]["tag"], "2019-357T22:37:00.001");
    assert_eq!(docs[0]["steps"][0]["stem"], "YT2_MAST_POINT");
    let Ok(path) = std::env::var("HPOM_SEQJSON_SCHEMA") else {
        println!("HPOM_SEQJSON_SCHEMA is not set: the SeqJSON files were not validated");
        return;
    };
    let schema: Json = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    // The schema bites: a sequence without metadata is refused.
    assert!(!validator.is_valid(&json!({"id": "x"})));
    for d in &docs {
        let errs: Vec<String> = validator.iter_errors(d).map(|e| e.to_string()).collect();
        assert!(errs.is_empty(), "{}: {errs:?}", d["id"]);
    }
}

/// The packer's rules, checked here with nothing of the packer's: returns what breaks.
fn breaks(
    cmds: &[UplinkCommand],
    windows: &[UplinkWindow],
    rules: &UplinkRules,
    p: &Packing,
) -> Vec<String> {
    let mut out = Vec::new();
    let mut count = vec![0usize; cmds.len() + 1];
    let mut previous_end = f64::MIN;
    let mut previous_last = 0usize;
    for (k, pkg) in p.packages.iter().enumerate() {
        let w = windows[pkg.window];
        let bytes: u64 =
            rules.overhead + pkg.commands.iter().map(|s| cmds[s - 1].bytes).sum::<u64>();
        if bytes != pkg.bytes {
            out.push(format!(
                "package {k}: {} bytes said, {bytes} counted",
                pkg.bytes
            ));
        }
        let seconds = bytes as f64 * 8.0 / w.bps;
        if pkg.start + 1e-6 < w.start || pkg.start + seconds > w.end + 1e-6 {
            out.push(format!("package {k} outside window {}", pkg.window));
        }
        if (pkg.end - pkg.start - seconds).abs() > 1e-6 {
            out.push(format!("package {k} takes the wrong time"));
        }
        let first = pkg
            .commands
            .iter()
            .map(|s| cmds[s - 1].time)
            .fold(f64::MAX, f64::min);
        if pkg.end > first - rules.lead_s + 1e-6 {
            out.push(format!("package {k} arrives too late"));
        }
        if pkg.start + 1e-6 < previous_end {
            out.push(format!("package {k} overlaps the one before"));
        }
        if rules.max_package.is_some_and(|m| bytes > m) {
            out.push(format!("package {k} too large"));
        }
        if pkg.commands.first().is_some_and(|s| *s <= previous_last) {
            out.push(format!("package {k} out of order"));
        }
        previous_end = pkg.end;
        previous_last = pkg.commands.last().copied().unwrap_or(previous_last);
        for s in &pkg.commands {
            count[*s] += 1;
        }
    }
    for u in &p.unplaced {
        count[u.seq()] += 1;
    }
    for (s, n) in count.iter().enumerate().skip(1) {
        if *n != 1 {
            out.push(format!("command {s} appears {n} times"));
        }
    }
    out
}

fn day() -> impl Strategy<Value = (Vec<UplinkCommand>, Vec<UplinkWindow>, UplinkRules)> {
    let windows =
        prop::collection::vec((10.0f64..5000.0, 10.0f64..3000.0, 100.0f64..20000.0), 1..5);
    let commands = prop::collection::vec((0.0f64..20000.0, 1u64..200), 0..60);
    let rules = (0u64..300, prop::option::of(200u64..2000), 0.0f64..120.0);
    (windows, commands, rules).prop_map(|(ws, cs, (overhead, max_package, lead_s))| {
        let mut t = 0.0;
        let windows = ws
            .into_iter()
            .map(|(gap, len, bps)| {
                let start = t + gap;
                t = start + len;
                UplinkWindow { start, end: t, bps }
            })
            .collect();
        let mut times: Vec<(f64, u64)> = cs;
        times.sort_by(|a, b| a.0.total_cmp(&b.0));
        let cmds = times
            .into_iter()
            .enumerate()
            .map(|(k, (time, bytes))| UplinkCommand {
                seq: k + 1,
                time,
                bytes,
            })
            .collect();
        (
            cmds,
            windows,
            UplinkRules {
                overhead,
                max_package,
                lead_s,
            },
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn packages_keep_their_rules((cmds, windows, rules) in day()) {
        let p = pack(&cmds, &windows, &rules);
        let b = breaks(&cmds, &windows, &rules, &p);
        prop_assert!(b.is_empty(), "{b:?}");
        prop_assert!(hpom::uplink::verify(&cmds, &windows, &rules, &p).is_empty());
    }

    /// A command alone in an empty window with room and lead time is never left out.
    #[test]
    fn a_lone_command_with_room_is_packaged(start in 0.0f64..1000.0, len in 100.0f64..1000.0, bytes in 1u64..100, at in 0.0f64..3000.0) {
        let w = UplinkWindow { start, end: start + len, bps: 1000.0 };
        let rules = UplinkRules { overhead: 10, max_package: None, lead_s: 5.0 };
        let c = UplinkCommand { seq: 1, time: at, bytes };
        let p = pack(&[c], &[w], &rules);
        let need = (bytes + 10) as f64 * 8.0 / 1000.0;
        let feasible = start + need <= (start + len).min(at - 5.0);
        prop_assert_eq!(p.packages.len() == 1, feasible);
    }

    /// A command timed at `first_delivery` (after a report at `report`) is packaged, and
    /// nothing is sent before the report.
    #[test]
    fn a_command_at_its_first_delivery_is_sent_after_the_report((cmds, windows, rules) in day(), report in 0.0f64..20_000.0) {
        let bytes = cmds.first().map_or(1, |c| c.bytes);
        if let Some(t) = hpom::uplink::first_delivery(&windows, &rules, bytes, report) {
            let seen = hpom::uplink::not_before(&windows, report);
            let c = UplinkCommand { seq: 1, time: t, bytes };
            let p = pack(&[c], &seen, &rules);
            prop_assert_eq!(p.packages.len(), 1, "{:?}", p);
            prop_assert!(p.packages[0].start >= report);
            prop_assert!(breaks(&[c], &seen, &rules, &p).is_empty());
        }
    }
}
