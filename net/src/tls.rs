//! TLS on the swarm's links (zenoh's `transport_tls`, endpoints `tls/HOST:PORT`).
//!
//! Why this file: the `--tls-ca`, `--tls-cert` and `--tls-key` files of every command
//! are read and checked here once, before any session or process, so that a missing,
//! unreadable or garbage file fails with its name instead of as an opaque handshake
//! error in some agent's log; and the `transport/link/tls/*` keys they set on a client
//! or a router configuration are written here only (`config.rs` calls in).
//!
//! What the files mean, on every command:
//! - the **CA** (`root_ca_certificate`): a client checks its router's certificate
//!   against it; a router given it accepts only clients whose own certificate it
//!   signed (mutual TLS, `enable_mtls`);
//! - the **certificate and key**: what a router presents to its clients
//!   (`listen_certificate`, `listen_private_key`) and what a client, or a router
//!   joining another router, presents when it connects (`connect_certificate`,
//!   `connect_private_key`).
//!
//! Names are verified (`verify_name_on_connect`, zenoh's default, set explicitly): a
//! router's certificate must name the address its clients dial, as an IP or DNS
//! subject alternative name — `127.0.0.1` for the agents a coordinator or a host
//! daemon spawns on its own machine.

use std::path::{Path, PathBuf};

use rustls::pki_types::pem::PemObject;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};

use crate::settings::{json_string, set};
use crate::NetError;

/// This process's certificate chain and its private key (PEM files).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Identity {
    pub cert: PathBuf,
    pub key: PathBuf,
}

/// Checked TLS files, as absolute paths (zenoh reads them again when it opens the
/// session; a spawned agent gets the same paths).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tls {
    /// The CA certificate(s) that verify the other end.
    pub ca: Option<PathBuf>,
    /// What this process presents.
    pub identity: Option<Identity>,
}

/// The files of one kind, for messages.
const CA: &str = "CA certificate";
const CERT: &str = "certificate";
const KEY: &str = "private key";

fn bad(what: &'static str, path: &Path, message: impl Into<String>) -> NetError {
    NetError::Tls {
        what,
        path: path.display().to_string(),
        message: message.into(),
    }
}

fn read_file(what: &'static str, path: &Path) -> Result<(PathBuf, Vec<u8>), NetError> {
    let bytes = std::fs::read(path).map_err(|e| bad(what, path, e.to_string()))?;
    let abs = std::fs::canonicalize(path).map_err(|e| bad(what, path, e.to_string()))?;
    Ok((abs, bytes))
}

/// Every PEM certificate in `bytes`; at least one.
fn certificates(
    what: &'static str,
    path: &Path,
    bytes: &[u8],
) -> Result<Vec<CertificateDer<'static>>, NetError> {
    let certs = CertificateDer::pem_slice_iter(bytes)
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| bad(what, path, format!("not PEM: {e}")))?;
    if certs.is_empty() {
        return Err(bad(
            what,
            path,
            "no PEM certificate in it (a `-----BEGIN CERTIFICATE-----` block)",
        ));
    }
    Ok(certs)
}

impl Tls {
    /// Reads and checks the files given: None when none is. A certificate needs its
    /// key and a key its certificate; the CA must hold X.509 certificates usable as
    /// trust anchors, the certificate file X.509 certificates (the leaf first), the
    /// key file one private key (PKCS#8, PKCS#1 or SEC1) that belongs to the leaf.
    /// Every error names the file.
    pub fn read(
        ca: Option<&Path>,
        cert: Option<&Path>,
        key: Option<&Path>,
    ) -> Result<Option<Tls>, NetError> {
        let ca = ca.map(read_ca).transpose()?;
        let identity = match (cert, key) {
            (None, None) => None,
            (Some(cert), Some(key)) => Some(read_identity(cert, key)?),
            (Some(cert), None) => {
                return Err(bad(CERT, cert, "given without its private key"));
            }
            (None, Some(key)) => {
                return Err(bad(KEY, key, "given without its certificate"));
            }
        };
        if ca.is_none() && identity.is_none() {
            return Ok(None);
        }
        Ok(Some(Tls { ca, identity }))
    }

    /// Whether a router with these files requires its clients' certificates
    /// (mutual TLS): when it has a CA to check them against.
    pub fn mutual(&self) -> bool {
        self.ca.is_some()
    }

    /// The `transport/link/tls` keys of a client (or of a router's links to other
    /// routers): the CA that checks the router, and this process's certificate when
    /// it has one (presented to a router that asks: mutual TLS).
    pub(crate) fn apply_connect(&self, c: &mut zenoh::Config) -> Result<(), NetError> {
        if let Some(ca) = &self.ca {
            set(c, "transport/link/tls/root_ca_certificate", &path_json(ca))?;
        }
        if let Some(id) = &self.identity {
            set(
                c,
                "transport/link/tls/connect_certificate",
                &path_json(&id.cert),
            )?;
            set(
                c,
                "transport/link/tls/connect_private_key",
                &path_json(&id.key),
            )?;
        }
        set(c, "transport/link/tls/verify_name_on_connect", "true")?;
        Ok(())
    }

    /// The keys of a router: [`Tls::apply_connect`] for its own links, its
    /// certificate for listening, and mutual TLS when it has a CA. Zenoh has one
    /// `enable_mtls` for both sides: a router with a CA asks its clients for a
    /// certificate and presents its own when it connects.
    pub(crate) fn apply_router(&self, c: &mut zenoh::Config) -> Result<(), NetError> {
        let Some(id) = &self.identity else {
            return Err(NetError::TlsSetup(
                "a router listening on TLS needs a certificate and its key".into(),
            ));
        };
        self.apply_connect(c)?;
        set(
            c,
            "transport/link/tls/listen_certificate",
            &path_json(&id.cert),
        )?;
        set(
            c,
            "transport/link/tls/listen_private_key",
            &path_json(&id.key),
        )?;
        let mtls = if self.mutual() { "true" } else { "false" };
        set(c, "transport/link/tls/enable_mtls", mtls)?;
        Ok(())
    }

    /// The keys of a client: [`Tls::apply_connect`], with `enable_mtls` on the
    /// client side meaning "present my certificate".
    pub(crate) fn apply_client(&self, c: &mut zenoh::Config) -> Result<(), NetError> {
        self.apply_connect(c)?;
        let present = if self.identity.is_some() {
            "true"
        } else {
            "false"
        };
        set(c, "transport/link/tls/enable_mtls", present)
    }
}

fn path_json(p: &Path) -> String {
    json_string(&p.to_string_lossy())
}

fn read_ca(path: &Path) -> Result<PathBuf, NetError> {
    let (abs, bytes) = read_file(CA, path)?;
    let mut roots = rustls::RootCertStore::empty();
    for (i, cert) in certificates(CA, path, &bytes)?.into_iter().enumerate() {
        roots.add(cert).map_err(|e| {
            bad(
                CA,
                path,
                format!(
                    "certificate {} is not a usable X.509 CA certificate: {e}",
                    i + 1
                ),
            )
        })?;
    }
    Ok(abs)
}

fn read_identity(cert_path: &Path, key_path: &Path) -> Result<Identity, NetError> {
    let (cert, cert_bytes) = read_file(CERT, cert_path)?;
    let (key, key_bytes) = read_file(KEY, key_path)?;
    let certs = certificates(CERT, cert_path, &cert_bytes)?;
    for (i, der) in certs.iter().enumerate() {
        rustls::server::ParsedCertificate::try_from(der).map_err(|e| {
            bad(
                CERT,
                cert_path,
                format!(
                    "certificate {} is not a valid X.509 certificate: {e}",
                    i + 1
                ),
            )
        })?;
    }
    let key_der = PrivateKeyDer::from_pem_slice(&key_bytes).map_err(|e| {
        bad(
            KEY,
            key_path,
            format!("no PEM private key (PKCS#8, PKCS#1 or SEC1) in it: {e}"),
        )
    })?;
    let signing = rustls::crypto::ring::sign::any_supported_type(&key_der)
        .map_err(|e| bad(KEY, key_path, format!("not a usable private key: {e}")))?;
    match rustls::sign::CertifiedKey::new(certs, signing).keys_match() {
        Ok(()) | Err(rustls::Error::InconsistentKeys(rustls::InconsistentKeys::Unknown)) => {}
        Err(rustls::Error::InconsistentKeys(_)) => {
            return Err(bad(
                KEY,
                key_path,
                format!("does not belong to the certificate {}", cert_path.display()),
            ));
        }
        Err(e) => return Err(bad(CERT, cert_path, e.to_string())),
    }
    Ok(Identity { cert, key })
}

/// Whether `endpoint` is a zenoh TLS endpoint (`tls/HOST:PORT`).
pub(crate) fn is_tls(endpoint: &str) -> bool {
    endpoint.starts_with("tls/")
}

#[cfg(test)]
mod tests;
