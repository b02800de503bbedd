//! The TLS files' checks and the zenoh keys they set, on certificates made here with
//! `rcgen` (a CA, a leaf it signed, and a stranger's self-signed leaf).

use std::path::{Path, PathBuf};

use rcgen::{BasicConstraints, CertificateParams, IsCa, Issuer, KeyPair};

use super::Tls;
use crate::{client_config_tls, router_config, NetError, RouterOptions};

struct Files {
    dir: PathBuf,
    ca: PathBuf,
    cert: PathBuf,
    key: PathBuf,
    other_key: PathBuf,
}

impl Drop for Files {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn files(tag: &str) -> Files {
    let dir = std::env::temp_dir().join(format!("net-tls-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut ca_params = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    let ca_key = KeyPair::generate().unwrap();
    let ca = ca_params.self_signed(&ca_key).unwrap();
    let issuer = Issuer::new(ca_params, ca_key);
    let leaf_key = KeyPair::generate().unwrap();
    let leaf = CertificateParams::new(vec!["127.0.0.1".to_owned(), "localhost".to_owned()])
        .unwrap()
        .signed_by(&leaf_key, &issuer)
        .unwrap();
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    Files {
        ca: write("ca.pem", ca.pem()),
        cert: write("cert.pem", leaf.pem()),
        key: write("key.pem", leaf_key.serialize_pem()),
        other_key: write("other.key", KeyPair::generate().unwrap().serialize_pem()),
        dir,
    }
}

fn message(e: NetError) -> String {
    e.to_string()
}

fn read(ca: Option<&Path>, cert: Option<&Path>, key: Option<&Path>) -> String {
    message(Tls::read(ca, cert, key).expect_err("must be refused"))
}

#[test]
fn good_files_set_the_tls_keys() {
    let f = files("good");
    assert_eq!(Tls::read(None, None, None).unwrap(), None);
    let tls = Tls::read(Some(&f.ca), Some(&f.cert), Some(&f.key))
        .unwrap()
        .unwrap();
    assert!(tls.mutual());
    assert!(tls.ca.as_ref().unwrap().is_absolute());
    let c = client_config_tls("tls/127.0.0.1:7447", 10, None, Some(&tls)).unwrap();
    let get = |c: &zenoh::Config, k: &str| c.get_json(&format!("transport/link/tls/{k}")).unwrap();
    assert!(get(&c, "root_ca_certificate").contains("ca.pem"));
    assert!(get(&c, "connect_certificate").contains("cert.pem"));
    assert!(get(&c, "connect_private_key").contains("key.pem"));
    assert_eq!(get(&c, "enable_mtls"), "true");
    assert_eq!(get(&c, "verify_name_on_connect"), "true");
    let r = router_config(&RouterOptions {
        listen: "tls/127.0.0.1:0".into(),
        connect: vec!["tls/10.0.0.1:7447".into()],
        tls: Some(tls.clone()),
        ..RouterOptions::default()
    })
    .unwrap();
    assert!(get(&r, "listen_certificate").contains("cert.pem"));
    assert!(get(&r, "listen_private_key").contains("key.pem"));
    assert!(get(&r, "connect_certificate").contains("cert.pem"));
    assert_eq!(get(&r, "enable_mtls"), "true");
    // A client with the CA only checks the router and presents nothing.
    let ca_only = Tls::read(Some(&f.ca), None, None).unwrap().unwrap();
    let c = client_config_tls("tls/127.0.0.1:7447", 10, None, Some(&ca_only)).unwrap();
    assert_eq!(get(&c, "enable_mtls"), "false");
    // A router without a CA does not ask its clients for certificates.
    let no_ca = Tls::read(None, Some(&f.cert), Some(&f.key))
        .unwrap()
        .unwrap();
    let r = router_config(&RouterOptions {
        listen: "tls/127.0.0.1:0".into(),
        tls: Some(no_ca),
        ..RouterOptions::default()
    })
    .unwrap();
    assert_eq!(get(&r, "enable_mtls"), "false");
}

#[test]
fn endpoints_must_fit_the_files() {
    let f = files("endpoints");
    let tls = Tls::read(Some(&f.ca), Some(&f.cert), Some(&f.key))
        .unwrap()
        .unwrap();
    let e = message(client_config_tls("tcp/127.0.0.1:7447", 10, None, Some(&tls)).unwrap_err());
    assert!(e.contains("tcp/127.0.0.1:7447 is not a tls/"), "{e}");
    let e = message(
        router_config(&RouterOptions {
            tls: Some(tls.clone()),
            ..RouterOptions::default()
        })
        .unwrap_err(),
    );
    assert!(e.contains("tcp/127.0.0.1:0 is not a tls/"), "{e}");
    let e = message(
        router_config(&RouterOptions {
            listen: "tls/127.0.0.1:0".into(),
            connect: vec!["tcp/10.0.0.1:7447".into()],
            tls: Some(tls),
            ..RouterOptions::default()
        })
        .unwrap_err(),
    );
    assert!(e.contains("tcp/10.0.0.1:7447 is not a tls/"), "{e}");
    let e = message(
        router_config(&RouterOptions {
            listen: "tls/127.0.0.1:0".into(),
            ..RouterOptions::default()
        })
        .unwrap_err(),
    );
    assert!(e.contains("needs a TLS certificate"), "{e}");
    let ca_only = Tls::read(Some(&f.ca), None, None).unwrap();
    let e = message(
        router_config(&RouterOptions {
            listen: "tls/127.0.0.1:0".into(),
            tls: ca_only,
            ..RouterOptions::default()
        })
        .unwrap_err(),
    );
    assert!(e.contains("needs a certificate and its key"), "{e}");
}

#[test]
fn bad_files_are_named() {
    let f = files("bad");
    let missing = f.dir.join("missing.pem");
    let e = read(Some(&f.ca), Some(&f.cert), Some(&missing));
    assert!(
        e.starts_with("TLS private key file ") && e.contains("missing.pem"),
        "{e}"
    );
    // A directory cannot be read as a file (whoever runs the test, root included).
    let e = read(Some(&f.ca), Some(&f.cert), Some(&f.dir));
    assert!(e.starts_with("TLS private key file "), "{e}");
    let garbage = f.dir.join("garbage.pem");
    std::fs::write(&garbage, "this is not a certificate\n").unwrap();
    let e = read(Some(&f.ca), Some(&garbage), Some(&f.key));
    assert!(
        e.contains("TLS certificate file") && e.contains("garbage.pem") && e.contains("no PEM"),
        "{e}"
    );
    let e = read(Some(&garbage), Some(&f.cert), Some(&f.key));
    assert!(
        e.contains("TLS CA certificate file") && e.contains("garbage.pem"),
        "{e}"
    );
    let e = read(Some(&f.ca), Some(&f.cert), Some(&garbage));
    assert!(
        e.contains("TLS private key file") && e.contains("garbage.pem"),
        "{e}"
    );
    // Well-formed PEM around bytes that are no certificate.
    let junk = f.dir.join("junk.pem");
    std::fs::write(
        &junk,
        "-----BEGIN CERTIFICATE-----\naGVsbG8gd29ybGQ=\n-----END CERTIFICATE-----\n",
    )
    .unwrap();
    let e = read(Some(&f.ca), Some(&junk), Some(&f.key));
    assert!(
        e.contains("junk.pem") && e.contains("not a valid X.509"),
        "{e}"
    );
    let e = read(Some(&junk), None, None);
    assert!(
        e.contains("junk.pem") && e.contains("CA certificate"),
        "{e}"
    );
    // A key that is not the certificate's.
    let e = read(Some(&f.ca), Some(&f.cert), Some(&f.other_key));
    assert!(
        e.contains("other.key") && e.contains("does not belong to the certificate"),
        "{e}"
    );
    // A certificate without its key, and the other way round.
    let e = read(None, Some(&f.cert), None);
    assert!(
        e.contains("cert.pem") && e.contains("without its private key"),
        "{e}"
    );
    let e = read(None, None, Some(&f.key));
    assert!(
        e.contains("key.pem") && e.contains("without its certificate"),
        "{e}"
    );
}
