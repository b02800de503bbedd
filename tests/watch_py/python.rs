//! The Python interpreter that runs `examples/python/watch.py`: `$AFFINE_PYTHON`
//! (what `.ci/run` exports), else the virtual environment `.ci/run` makes,
//! `${XDG_CACHE_HOME:-$HOME/.cache}/affine-swarm/venv`, created here (with
//! `python3 -m venv` and the pinned `eclipse-zenoh` of
//! `examples/python/requirements.txt`, from PyPI) when it is missing or holds
//! another version. Every command has a deadline.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use crate::support::{read, repo};

/// `examples/python/requirements.txt`.
pub fn requirements() -> PathBuf {
    repo()
        .join("examples")
        .join("python")
        .join("requirements.txt")
}

/// The pinned version, `eclipse-zenoh==X` in requirements.txt.
pub fn pinned() -> String {
    let text = read(&requirements());
    text.lines()
        .find_map(|l| l.trim().strip_prefix("eclipse-zenoh=="))
        .map(|v| v.trim().to_owned())
        .expect("requirements.txt pins eclipse-zenoh==<version>")
}

/// Runs `cmd` to its end, killing it after `limit`.
pub fn output_within(mut cmd: Command, limit: Duration, what: &str) -> Output {
    let dir = tempfile::tempdir().expect("tempdir");
    let (out_path, err_path) = (dir.path().join("out"), dir.path().join("err"));
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    let deadline = Instant::now() + limit;
    let status = loop {
        if let Some(status) = child.try_wait().expect("polling a child") {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{what}: not done within {limit:?}\nstderr:\n{}",
                read(&err_path)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: std::fs::read(&out_path).unwrap_or_default(),
        stderr: std::fs::read(&err_path).unwrap_or_default(),
    }
}

/// The eclipse-zenoh version `python` imports, if it imports zenoh at all.
fn zenoh_version(python: &Path) -> Option<String> {
    if !python.is_file() {
        return None;
    }
    let mut cmd = Command::new(python);
    cmd.args([
        "-c",
        "import importlib.metadata as m, zenoh; print(m.version('eclipse-zenoh'))",
    ]);
    let out = output_within(cmd, Duration::from_secs(60), "checking the zenoh module");
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

fn venv_dir() -> PathBuf {
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(|| repo().join("target").join("tools"));
    cache.join("affine-swarm").join("venv")
}

/// The interpreter with the pinned zenoh module (found or made once per test binary:
/// the tests of this binary run on parallel threads).
pub fn interpreter() -> PathBuf {
    static FOUND: OnceLock<PathBuf> = OnceLock::new();
    FOUND.get_or_init(find_or_make).clone()
}

fn find_or_make() -> PathBuf {
    let want = pinned();
    if let Some(p) = std::env::var_os("AFFINE_PYTHON").filter(|p| !p.is_empty()) {
        let python = PathBuf::from(p);
        match zenoh_version(&python) {
            Some(v) if v == want => return python,
            found => panic!(
                "AFFINE_PYTHON={} has eclipse-zenoh {found:?}, not {want} (pinned in {}): \
                 `.ci/run` makes a virtual environment that has it, or unset AFFINE_PYTHON and \
                 this test makes one",
                python.display(),
                requirements().display()
            ),
        }
    }
    let venv = venv_dir();
    let python = venv.join("bin").join("python");
    if zenoh_version(&python).as_deref() == Some(want.as_str()) {
        return python;
    }
    eprintln!(
        "AFFINE_PYTHON is unset: making {} with eclipse-zenoh=={want} from PyPI",
        venv.display()
    );
    std::fs::create_dir_all(venv.parent().expect("a parent")).expect("creating the cache dir");
    let mut make = Command::new("python3");
    make.args(["-m", "venv", "--clear"]).arg(&venv);
    let out = output_within(make, Duration::from_secs(180), "python3 -m venv");
    assert!(
        out.status.success(),
        "python3 -m venv {} failed (Debian needs the python3-venv package):\n{}",
        venv.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let mut pip = Command::new(&python);
    pip.args(["-m", "pip", "install", "-q", "-r"])
        .arg(requirements());
    let out = output_within(pip, Duration::from_secs(600), "pip install eclipse-zenoh");
    assert!(
        out.status.success(),
        "pip install -r {} failed (it needs PyPI):\n{}",
        requirements().display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let found = zenoh_version(&python);
    assert_eq!(
        found.as_deref(),
        Some(want.as_str()),
        "the new virtual environment does not import eclipse-zenoh {want}"
    );
    python
}

/// `examples/python/watch.py`.
pub fn watch_py() -> PathBuf {
    repo().join("examples").join("python").join("watch.py")
}
