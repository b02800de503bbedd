//! `coordinator chaos --hosts-netns 2` (issue 22): the chaos run over two host
//! daemons in network namespaces it makes itself.
//!
//! - A real-time run of Case 1 struck by a kill, two link outages (one shorter than
//!   the hang timeout, one longer) and a host daemon killed and started again passes
//!   every end check; chaos.json shows each kind injected, detected (or, the short
//!   outage, survived) and back; no namespace of the run is left.
//! - A host that stays down past `--host-back-ms` ends the run with a report
//!   naming the host, without a hang, leaving no process and no namespace.
//!
//! Needs root (network namespaces), as CI has. One swarm at a time (`serial`).

mod runtime_support;

use std::time::Duration;

use runtime_support::*;
use serde_json::Value;

/// The run's namespaces still there (`ach<pid>-…`, see `chaos/lan.rs`).
fn namespaces_of(pid: u32) -> Vec<String> {
    let prefix = format!("ach{pid}-");
    std::fs::read_dir("/run/netns")
        .map(|d| {
            d.flatten()
                .filter_map(|e| e.file_name().to_str().map(str::to_owned))
                .filter(|n| n.starts_with(&prefix))
                .collect()
        })
        .unwrap_or_default()
}

fn check<'a>(chaos: &'a Value, name: &str) -> &'a Value {
    chaos["checks"]
        .as_array()
        .expect("checks")
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no {name} check"))
}

#[test]
fn a_chaos_run_over_namespaced_hosts_survives_links_and_hosts() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("chaos");
    let cfg = config("case1-state.toml");
    let mut c = Coordinator::start(
        &[
            "chaos",
            &cfg.to_string_lossy(),
            "--scenario",
            "nominal",
            "--seconds",
            "45",
            "--seed",
            "11",
            "--hosts-netns",
            "2",
            "--faults",
            "kill=3/min,link=6/min,host=2/min",
            "--hang-timeout-ms",
            "3000",
            "--quiet",
        ],
        &out,
    );
    let pid = c.pid();
    let f = c.wait(Duration::from_secs(150));
    let text = read(&out.join("chaos.json"));
    assert!(
        f.status.success(),
        "chaos failed ({}):\nstdout:\n{}\nstderr:\n{}\nchaos.json:\n{text}",
        f.status,
        f.stdout,
        f.stderr
    );
    eprintln!("{}", f.stdout);
    let chaos: Value = serde_json::from_str(&text).expect("chaos.json parses");
    assert_eq!(chaos["passed"], true, "{text}");
    for c in chaos["checks"].as_array().expect("checks") {
        assert_eq!(c["ok"], true, "check {c}");
    }
    let faults = chaos["faults"].as_array().expect("faults");
    let of = |kind: &str| -> Vec<&Value> {
        faults
            .iter()
            .filter(|f| f["kind"] == kind && !f["injected_s"].is_null())
            .collect()
    };
    for kill in of("kill") {
        assert!(
            !kill["restarted_pid"].is_null() && !kill["back_s"].is_null(),
            "{kill}"
        );
    }
    let hosts = of("host");
    assert_eq!(hosts.len(), 1, "{text}");
    for h in hosts {
        let rec = &h["host"];
        assert_eq!(h["detected_by"], "host token gone (liveliness)", "{h}");
        assert_eq!(
            rec["restarted"], rec["agents"],
            "every agent restarted: {h}"
        );
        assert!(
            !rec["new_daemon_pid"].is_null() && !rec["host_back_s"].is_null(),
            "{h}"
        );
        assert!(!h["back_s"].is_null(), "{h}");
    }
    let links = of("link");
    assert_eq!(links.len(), 2, "{text}");
    let hang_ms = 3000.0;
    let (short, long): (Vec<&Value>, Vec<&Value>) = links
        .into_iter()
        .partition(|l| l["host"]["down_ms"].as_f64().unwrap() < hang_ms);
    assert_eq!((short.len(), long.len()), (1, 1), "{text}");
    // Survived: nothing detected, nobody restarted, up again.
    let s = short[0];
    assert!(s["detected_s"].is_null(), "{s}");
    assert_eq!(s["host"]["restarted"].as_array().unwrap().len(), 0, "{s}");
    assert!(
        !s["back_s"].is_null() && !s["host"]["up_s"].is_null(),
        "{s}"
    );
    // Detected (its host cut off), its agents restarted, up and back.
    let l = long[0];
    assert!(!l["detected_s"].is_null(), "{l}");
    assert!(
        !l["host"]["restarted"].as_array().unwrap().is_empty(),
        "{l}"
    );
    assert!(
        !l["back_s"].is_null() && !l["host"]["up_s"].is_null(),
        "{l}"
    );
    let totals = &chaos["totals"];
    assert_eq!(totals["events_counted"], totals["events_reported"]);
    let leftovers = check(&chaos, "leftovers");
    assert!(
        leftovers["detail"]
            .as_str()
            .unwrap()
            .contains("network namespace"),
        "{leftovers}"
    );
    assert!(namespaces_of(pid).is_empty(), "{:?}", namespaces_of(pid));
    let r = report(&out, "nominal");
    for a in &r.agents {
        let w = a.wire.as_ref().expect("wire figures");
        assert_eq!(w.events_counted, w.events_reported, "agent {}", a.id);
        assert!(
            w.host.as_deref().is_some_and(|h| h.starts_with('h')),
            "agent {}",
            a.id
        );
    }
}

#[test]
fn a_host_that_stays_down_ends_the_chaos_run_with_a_report() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("chaos");
    let cfg = config("case1-state.toml");
    let mut c = Coordinator::start(
        &[
            "chaos",
            &cfg.to_string_lossy(),
            "--scenario",
            "nominal",
            "--seconds",
            "25",
            "--seed",
            "3",
            "--hosts-netns",
            "2",
            "--faults",
            "host=1/min",
            "--host-back-ms",
            "500",
            "--quiet",
        ],
        &out,
    );
    let pid = c.pid();
    let f = c.wait(Duration::from_secs(90));
    assert!(!f.status.success(), "{}", f.stdout);
    assert!(f.stderr.contains("check(s) failed: run"), "{}", f.stderr);
    // Ended by the host's deadline, long before the run's 25 s.
    assert!(f.elapsed < Duration::from_secs(40), "{:?}", f.elapsed);
    let chaos: Value =
        serde_json::from_str(&read(&out.join("chaos.json"))).expect("chaos.json parses");
    assert_eq!(chaos["passed"], false);
    let err = chaos["run_error"].as_str().expect("the run's failure");
    assert!(
        err.contains("was lost mid-run") && err.contains("did not come back within 500 ms"),
        "{err}"
    );
    let host = &chaos["faults"][0];
    let name = host["host"]["name"].as_str().expect("the host struck");
    assert!(err.contains(&format!("host {name} ")), "{err}");
    assert!(!host["detected_s"].is_null(), "{host}");
    for name in ["orphans", "leftovers"] {
        assert_eq!(check(&chaos, name)["ok"], true, "{}", check(&chaos, name));
    }
    assert!(namespaces_of(pid).is_empty(), "{:?}", namespaces_of(pid));
}
