//! The uplink of the accepted CE-4 session over real HTTP: the packages against the job's
//! communication windows and the commands, their hashes against the served bytes, the
//! SeqJSON of a package and of the day against the published schema (when
//! `HPOM_SEQJSON_SCHEMA` names it), an unknown package and a session not accepted.

use crate::helpers::*;
use crate::sessions::{ce4_session, drive};
use reqwest::StatusCode;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::time::Duration;

/// Seconds since the epoch of an ISO 8601 time.
fn at(v: &Value) -> f64 {
    hpom::time::Utc::parse(v.as_str().unwrap()).unwrap().0
}

/// The manifest `uplink_sha256` covers, written here from the served packages.
fn manifest(packages: &[Value]) -> String {
    let mut out = String::from("package,window,uplink_start,uplink_end,bytes,commands,sha256\n");
    for p in packages {
        let seqs: Vec<String> = p["commands"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.to_string())
            .collect();
        out += &format!(
            "{},{},{},{},{},{},{}\n",
            p["package"],
            p["window"],
            p["uplink_start"].as_str().unwrap(),
            p["uplink_end"].as_str().unwrap(),
            p["bytes"],
            seqs.join(" "),
            p["sha256"].as_str().unwrap()
        );
    }
    out
}

/// Checks the packages against the job's windows, the commands and the CSV bytes.
fn check_packages(up: &Value, commands: &[Value], csv: &str) {
    let windows = ce4_scenario()["forecasts"]["communication"].clone();
    let windows = windows.as_array().unwrap();
    let packages = up["packages"].as_array().unwrap();
    assert!(!packages.is_empty(), "{up}");
    let by_seq: BTreeMap<u64, &Value> = commands
        .iter()
        .map(|c| (c["seq"].as_u64().unwrap(), c))
        .collect();
    let mut count: BTreeMap<u64, usize> = BTreeMap::new();
    let mut link_free = f64::MIN;
    for (k, p) in packages.iter().enumerate() {
        assert_eq!(p["package"], k + 1, "{p}");
        let w = &windows[p["window"].as_u64().unwrap() as usize];
        let (start, end) = (at(&p["uplink_start"]), at(&p["uplink_end"]));
        assert!(
            start >= at(&w["start"]) && end <= at(&w["end"]),
            "{p} outside {w}"
        );
        assert!(
            start >= link_free,
            "package {} overlaps the one before",
            k + 1
        );
        link_free = end;
        let seqs: Vec<u64> = p["commands"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_u64().unwrap())
            .collect();
        let first = by_seq[&seqs[0]];
        assert!(end <= at(&first["start"]), "{p} ends after {first}");
        let mut own = csv.lines().next().unwrap().to_string() + "\n";
        for s in &seqs {
            *count.entry(*s).or_default() += 1;
            assert_eq!(by_seq[s]["package"], p["package"], "command {s}");
            assert_eq!(by_seq[s]["window"], p["window"], "command {s}");
            own += csv.lines().nth(*s as usize).unwrap();
            own += "\n";
        }
        assert_eq!(p["sha256"], hpom::run::sha256_hex(own.as_bytes()), "{p}");
    }
    assert_eq!(count.len(), commands.len(), "not every command is packaged");
    assert!(count.values().all(|&n| n == 1), "{count:?}");
    // Packages sorted by send time are the packages as served.
    assert!(
        packages
            .windows(2)
            .all(|w| at(&w[0]["uplink_start"]) <= at(&w[1]["uplink_start"]))
    );
    assert_eq!(
        up["uplink_sha256"],
        hpom::run::sha256_hex(manifest(packages).as_bytes())
    );
    assert_eq!(up["commands_sha256"], hpom::run::sha256_hex(csv.as_bytes()));
    // Every window is listed; each carries what its packages take, within its capacity.
    let served = up["windows"].as_array().unwrap();
    assert_eq!(served.len(), windows.len());
    for (k, w) in served.iter().enumerate() {
        assert_eq!(w["window"], k);
        assert_eq!(at(&w["start"]), at(&windows[k]["start"]));
        assert_eq!(at(&w["end"]), at(&windows[k]["end"]));
        let used: u64 = packages
            .iter()
            .filter(|p| p["window"] == k)
            .map(|p| p["bytes"].as_u64().unwrap())
            .sum();
        assert_eq!(w["used_bytes"], used);
        assert!(used <= w["capacity_bytes"].as_u64().unwrap(), "{w}");
    }
}

/// Validates SeqJSON documents against the published schema, or says why not.
fn validate_seqjson(docs: &[&Value]) {
    let Ok(path) = std::env::var("HPOM_SEQJSON_SCHEMA") else {
        eprintln!("skipped: HPOM_SEQJSON_SCHEMA is not set, the served SeqJSON was not validated");
        return;
    };
    let schema: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let validator = jsonschema::validator_for(&schema).unwrap();
    assert!(!validator.is_valid(&json!({"id": "x"})), "the schema bites");
    for d in docs {
        let errs: Vec<String> = validator.iter_errors(d).map(|e| e.to_string()).collect();
        assert!(errs.is_empty(), "{}: {errs:?}", d["id"]);
    }
}

#[tokio::test]
async fn the_accepted_ce4_commands_are_packaged_into_their_windows() {
    let app = spawn_app().await;
    let id = ce4_session(&app).await;
    let base = format!("/api/v1/sessions/{id}");
    // Not accepted yet: every uplink resource is a 409 with the commands' code.
    for path in ["uplink", "uplink/1/seq.json", "uplink/day.seq.json"] {
        let r = app.get(&format!("{base}/{path}")).await;
        assert_problem(&r, StatusCode::CONFLICT, "not_accepted");
    }
    let s = drive(&app, &id, Duration::from_secs(240)).await;
    assert_eq!(s["stage"], "accepted", "{s}");

    let c = app.get(&format!("{base}/commands")).await;
    assert_eq!(c.status, StatusCode::OK, "{}", c.text);
    let commands = c.body["commands"].as_array().unwrap();
    let first = &commands[0];
    assert_eq!(first["behavior_id"], "b02", "{first}");
    assert_eq!(first["name"], "mast_pointing", "{first}");
    assert_eq!(first["start"], "2019-12-23T22:37:00.001Z", "{first}");
    assert_eq!(first["stem"], "YT2_MAST_POINT", "{first}");
    assert!(first["bytes"].as_u64().unwrap() > 0);
    let arg = &first["args"][0];
    assert!(arg["name"].is_string() && arg["type"].is_string() && arg["text"].is_string());
    let csv = app.get(&format!("{base}/commands.csv")).await.text;

    let up = app.get(&format!("{base}/uplink")).await;
    assert_eq!(up.status, StatusCode::OK, "{}", up.text);
    check_packages(&up.body, commands, &csv);
    assert_eq!(up.body["commands_sha256"], c.body["sha256"]);
    assert_eq!(up.body["uplink_sha256"], c.body["uplink_sha256"]);

    let one = app.get(&format!("{base}/uplink/1/seq.json")).await;
    assert_eq!(one.status, StatusCode::OK, "{}", one.text);
    assert!(
        one.headers["content-type"]
            .to_str()
            .unwrap()
            .starts_with("application/json")
    );
    assert_eq!(one.body["metadata"]["package"], 1);
    assert_eq!(
        one.body["metadata"]["sha256"],
        up.body["packages"][0]["sha256"]
    );
    assert_eq!(one.body["steps"][0]["stem"], "YT2_MAST_POINT");
    assert_eq!(one.body["steps"][0]["time"]["tag"], "2019-357T22:37:00.001");
    let day = app.get(&format!("{base}/uplink/day.seq.json")).await;
    assert_eq!(day.status, StatusCode::OK, "{}", day.text);
    assert_eq!(day.body["steps"].as_array().unwrap().len(), commands.len());
    assert_eq!(day.body["metadata"]["commands_sha256"], c.body["sha256"]);
    assert_eq!(
        day.body["metadata"]["uplink_sha256"],
        up.body["uplink_sha256"]
    );
    validate_seqjson(&[&one.body, &day.body]);

    let n = up.body["packages"].as_array().unwrap().len();
    for k in [0, n + 1, 1_000_000] {
        let r = app.get(&format!("{base}/uplink/{k}/seq.json")).await;
        assert_problem(&r, StatusCode::NOT_FOUND, "not_found");
    }
    let r = app.get(&format!("{base}/uplink/one/seq.json")).await;
    assert_problem(&r, StatusCode::BAD_REQUEST, "invalid_id");

    // The sign-off shows the uplink's hashes beside the commands'.
    let r = app
        .post(
            &format!("{base}/signoff"),
            &json!({"revision": s["revision"], "by": "FD uplink"}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.text);
    assert_eq!(r.body["sha256"], c.body["sha256"]);
    assert_eq!(r.body["uplink_sha256"], up.body["uplink_sha256"]);
    assert_eq!(r.body["packages"].as_array().unwrap().len(), n);
    assert_eq!(
        r.body["packages"][0]["sha256"],
        up.body["packages"][0]["sha256"]
    );
    app.stop().await;
}
