//! Certificates for the TLS tests, made at run time with `rcgen` and written to the
//! test's temporary directory: the swarm's CA, one certificate it signed that every
//! process of the swarm presents (routers to their clients, clients and routers
//! joining a router to it), and a stranger's certificate signed by another CA.
//!
//! The swarm's certificate names every address its routers are dialled at (IP
//! subject alternative names: 127.0.0.1 for the agents of each router on its own
//! machine, the test LAN's coordinator address for host daemons), since clients
//! verify the name (zenoh's `verify_name_on_connect`, which this project keeps on).
//! It carries both the server and the client purposes.

use std::path::{Path, PathBuf};

use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};

/// The files of one test.
pub struct Pki {
    pub ca: PathBuf,
    pub cert: PathBuf,
    pub key: PathBuf,
    /// Signed by a CA the swarm does not know.
    pub stranger_cert: PathBuf,
    pub stranger_key: PathBuf,
}

impl Pki {
    /// `--tls-ca CA --tls-cert CERT --tls-key KEY`.
    pub fn flags(&self) -> Vec<String> {
        let s = |p: &Path| p.to_string_lossy().into_owned();
        vec![
            "--tls-ca".into(),
            s(&self.ca),
            "--tls-cert".into(),
            s(&self.cert),
            "--tls-key".into(),
            s(&self.key),
        ]
    }
}

fn ca(name: &str) -> (rcgen::Certificate, Issuer<'static, KeyPair>) {
    let mut params = CertificateParams::new(Vec::<String>::new()).expect("CA params");
    params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    params.distinguished_name.push(DnType::CommonName, name);
    params.key_usages = vec![
        KeyUsagePurpose::KeyCertSign,
        KeyUsagePurpose::CrlSign,
        KeyUsagePurpose::DigitalSignature,
    ];
    let key = KeyPair::generate().expect("CA key");
    let cert = params.self_signed(&key).expect("CA certificate");
    (cert, Issuer::new(params, key))
}

fn leaf(names: &[&str], issuer: &Issuer<'static, KeyPair>) -> (rcgen::Certificate, KeyPair) {
    let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    let mut params = CertificateParams::new(names).expect("leaf params");
    params
        .distinguished_name
        .push(DnType::CommonName, "affine-swarm");
    params.key_usages = vec![KeyUsagePurpose::DigitalSignature];
    params.extended_key_usages = vec![
        ExtendedKeyUsagePurpose::ServerAuth,
        ExtendedKeyUsagePurpose::ClientAuth,
    ];
    params.use_authority_key_identifier_extension = true;
    let key = KeyPair::generate().expect("leaf key");
    let cert = params.signed_by(&key, issuer).expect("leaf certificate");
    (cert, key)
}

/// A CA, the swarm's certificate naming `names` (IPs or DNS names) and a stranger's
/// with the same names, in `dir`.
pub fn make(dir: &Path, names: &[&str]) -> Pki {
    std::fs::create_dir_all(dir).expect("creating the certificates' dir");
    let write = |file: &str, text: String| {
        let p = dir.join(file);
        std::fs::write(&p, text).unwrap_or_else(|e| panic!("writing {}: {e}", p.display()));
        p
    };
    let (ca_cert, issuer) = ca("affine-swarm test CA");
    let (cert, key) = leaf(names, &issuer);
    let (_, other) = ca("a stranger's CA");
    let (stranger, stranger_key) = leaf(names, &other);
    Pki {
        ca: write("ca.pem", ca_cert.pem()),
        cert: write("swarm.pem", cert.pem()),
        key: write("swarm.key", key.serialize_pem()),
        stranger_cert: write("stranger.pem", stranger.pem()),
        stranger_key: write("stranger.key", stranger_key.serialize_pem()),
    }
}
