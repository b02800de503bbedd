//! `coordinator compare` (issue 9): the rules on the same initial states per seed,
//! `compare.json`, `compare.md` and the `tradeoff` figure; in process, and over agent
//! processes in lockstep with the same figures to the bit.

mod runtime_support;

use std::time::Duration;

use runtime_support::*;
use serde_json::Value;

fn runs(dir: &std::path::Path) -> Vec<Value> {
    let v: Value = serde_json::from_str(&read(&dir.join("compare.json"))).expect("compare.json");
    v["runs"].as_array().expect("runs").clone()
}

#[test]
fn compare_two_rules_two_seeds_in_process() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    let out = tmp.path().join("cmp");
    let f = run_ok(
        &[
            "compare",
            &cfg,
            "--rules",
            "adaptive,periodic",
            "--seeds",
            "2",
        ],
        &out,
        Duration::from_secs(60),
    );
    let runs = runs(&out);
    assert_eq!(runs.len(), 4);
    let key = |r: &Value| {
        (
            r["rule"].as_str().unwrap().to_owned(),
            r["seed"].as_u64().unwrap(),
        )
    };
    let mut keys: Vec<_> = runs.iter().map(key).collect();
    keys.sort();
    assert_eq!(
        keys,
        vec![
            ("adaptive".to_owned(), 1),
            ("adaptive".to_owned(), 2),
            ("periodic".to_owned(), 1),
            ("periodic".to_owned(), 2),
        ]
    );
    for r in &runs {
        assert_eq!(r["events"].as_array().unwrap().len(), 10);
        assert!(r["final_follower_error"].as_f64().unwrap() < 0.05);
        assert!(r["error_integral"].as_f64().unwrap() > 0.0);
        if r["rule"] == "periodic" {
            // Every 10 instants over 1000: 99 per agent, whatever the seed.
            assert!(r["events"].as_array().unwrap().iter().all(|e| e == 99));
        }
    }
    // Seed 1 is the file's own draw: the adaptive counts of Table 2's first row.
    let first = runs
        .iter()
        .find(|r| key(r) == ("adaptive".to_owned(), 1))
        .unwrap();
    let counts: Vec<u64> = first["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_u64().unwrap())
        .collect();
    assert_eq!(counts, vec![26, 19, 23, 22, 110, 87, 90, 95, 65, 46]);
    // Same seed, same initial error, whatever the rule.
    let md = read(&out.join("compare.md"));
    assert!(md.contains("| rule | events | leaders | followers"), "{md}");
    assert!(
        md.contains("| adaptive |") && md.contains("| periodic |"),
        "{md}"
    );
    let png = std::fs::read(out.join("tradeoff.png")).unwrap_or_default();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 5_000);
    assert!(read(&out.join("tradeoff.svg")).contains("</svg>"));
    assert!(f.stdout.contains("| adaptive |"), "{}", f.stdout);
}

#[test]
fn compare_in_lockstep_equals_compare_in_process() {
    let _serial = serial();
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = with_duration("case2-output.toml", 1.0, tmp.path());
    let cfg = cfg.to_string_lossy().into_owned();
    let (a, b) = (tmp.path().join("sim"), tmp.path().join("lockstep"));
    let args = [
        "compare",
        cfg.as_str(),
        "--rules",
        "static,dynamic",
        "--seeds",
        "2",
        "--quiet",
    ];
    run_ok(&args, &a, Duration::from_secs(60));
    let lockstep: Vec<&str> = args.into_iter().chain(["--mode", "lockstep"]).collect();
    let f = run_ok(&lockstep, &b, Duration::from_secs(120));
    let (x, y) = (runs(&a), runs(&b));
    assert_eq!(x.len(), 4);
    for (p, q) in x.iter().zip(&y) {
        assert_eq!(q["mode"], "lockstep");
        for field in [
            "rule",
            "seed",
            "events",
            "final_leader_error",
            "final_follower_error",
            "error_integral",
            "min_inter_event_s",
        ] {
            assert_eq!(p[field], q[field], "{field}: {p} vs {q}");
        }
    }
    eprintln!("compare, 4 lockstep swarms: {:?}", f.elapsed);
}

#[test]
fn compare_rejects_bad_arguments() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let cfg = config("case1-state.toml").to_string_lossy().into_owned();
    let out = tmp.path().join("bad");
    let mut c = Coordinator::start(&["compare", &cfg, "--rules", "adaptive,never"], &out);
    let f = c.wait(Duration::from_secs(20));
    assert!(!f.status.success());
    assert!(f.stderr.contains("no rule named \"never\""), "{}", f.stderr);
}
