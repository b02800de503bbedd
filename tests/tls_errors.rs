//! TLS files and flags that are wrong (issue 22, part 3; the TLS runs are in
//! `tls.rs`): missing, unreadable and garbage files — on `run`, `host`, `agent` and
//! `monitor` — fail with a non-zero exit and a message naming the file, before any
//! process or socket; a certificate without its key, a router without the CA and TLS
//! files on a `tcp/` endpoint are refused. Certificates are made at run time
//! (`runtime_support::certs`); every wait has a deadline; no swarm runs.

mod runtime_support;

use std::path::Path;

use runtime_support::*;

#[test]
fn bad_tls_files_are_named_before_any_process() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path();
    let pki = certs::make(&dir.join("certs"), &["127.0.0.1"]);
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let (ca, cert, key) = (s(&pki.ca), s(&pki.cert), s(&pki.key));
    let missing = s(&dir.join("missing.key"));
    let garbage = dir.join("garbage.pem");
    std::fs::write(&garbage, "not a certificate at all\n").expect("garbage");
    let garbage = s(&garbage);
    let a_dir = s(&dir.join("certs"));
    let cfg = s(&config("case1-state.toml"));
    let out = s(&dir.join("out"));
    let run = |ca: &str, cert: &str, key: &str| -> Vec<String> {
        [
            "run",
            &cfg,
            "--scenario",
            "nominal",
            "--out",
            &out,
            "--tls-ca",
            ca,
            "--tls-cert",
            cert,
            "--tls-key",
            key,
        ]
        .iter()
        .map(|x| x.to_string())
        .collect()
    };
    for (args, needles) in [
        (
            run(&ca, &cert, &missing),
            vec!["TLS private key file", "missing.key"],
        ),
        (
            run(&ca, &cert, &a_dir),
            vec!["TLS private key file", "certs"],
        ),
        (
            run(&ca, &garbage, &key),
            vec!["TLS certificate file", "garbage.pem", "no PEM certificate"],
        ),
        (
            run(&garbage, &cert, &key),
            vec!["TLS CA certificate file", "garbage.pem"],
        ),
        (
            run(&ca, &cert, &s(&pki.stranger_key)),
            vec!["stranger.key", "does not belong to the certificate"],
        ),
    ] {
        fails_with(&strs(&args), dir, 1, &needles);
    }
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        // Root reads any file; others are refused a key they may not read.
        let locked = dir.join("locked.key");
        std::fs::copy(&pki.key, &locked).expect("copy");
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).expect("chmod");
        let args = run(&ca, &cert, &s(&locked));
        fails_with(
            &strs(&args),
            dir,
            1,
            &["TLS private key file", "locked.key"],
        );
    }
    // Nothing was started: no run.json, no agent log.
    assert!(!dir.join("out").join("run.json").exists());
    let host_dir = s(&dir.join("host"));
    fails_with(
        &[
            "host",
            "--connect",
            "tls/127.0.0.1:1",
            "--name",
            "h",
            "--dir",
            &host_dir,
            "--tls-ca",
            &ca,
            "--tls-cert",
            &garbage,
            "--tls-key",
            &key,
        ],
        dir,
        1,
        &["TLS certificate file", "garbage.pem"],
    );
    fails_with(
        &[
            "agent",
            "--id",
            "1",
            "--run",
            "r",
            "--connect",
            "tls/127.0.0.1:1",
            "--tls-ca",
            &garbage,
        ],
        dir,
        1,
        &["TLS CA certificate file", "garbage.pem"],
    );
    fails_with(
        &[
            "monitor",
            "--connect",
            "tls/127.0.0.1:1",
            "--tls-ca",
            &ca,
            "--tls-cert",
            &cert,
            "--tls-key",
            &missing,
        ],
        dir,
        1,
        &["TLS private key file", "missing.key"],
    );
}

#[test]
fn tls_flags_that_do_not_fit_are_refused() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path();
    let pki = certs::make(&dir.join("certs"), &["127.0.0.1"]);
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let (ca, cert, key) = (s(&pki.ca), s(&pki.cert), s(&pki.key));
    let cfg = s(&config("case1-state.toml"));
    let out = s(&dir.join("out"));
    let run = ["run", &cfg, "--scenario", "nominal", "--out", &out];
    let with = |extra: &[&str]| -> Vec<String> {
        run.iter().chain(extra).map(|x| x.to_string()).collect()
    };
    let check = |extra: &[&str], code: i32, needles: &[&str]| {
        let args = with(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with(&args, dir, code, needles);
    };
    // A certificate without its key is a usage error.
    check(&["--tls-cert", &cert], 2, &["--tls-key"]);
    // The coordinator's router needs the CA (its agents check it, it checks them).
    check(
        &["--tls-cert", &cert, "--tls-key", &key],
        1,
        &["needs --tls-ca"],
    );
    check(&["--tls-ca", &ca], 1, &["needs --tls-cert and --tls-key"]);
    // TLS files on a plain TCP endpoint would be ignored by zenoh: refused.
    check(
        &[
            "--listen",
            "tcp/127.0.0.1:0",
            "--tls-ca",
            &ca,
            "--tls-cert",
            &cert,
            "--tls-key",
            &key,
        ],
        1,
        &["tcp/127.0.0.1:0 is not a tls/HOST:PORT endpoint"],
    );
    fails_with(
        &[
            "agent",
            "--id",
            "1",
            "--run",
            "r",
            "--connect",
            "tcp/127.0.0.1:1",
            "--tls-ca",
            &ca,
        ],
        dir,
        1,
        &["tcp/127.0.0.1:1 is not a tls/HOST:PORT endpoint"],
    );
    assert!(!dir.join("out").join("run.json").exists());
}
