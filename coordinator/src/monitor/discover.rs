//! Finding a running swarm from its files: the newest `run.json` under an output
//! directory whose coordinator process is still alive. `monitor` attaches to it by
//! endpoint and run id; `monitor --web` also reads its scenario and plans.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde_json::Value;

/// The newest `run.json` under `out` (searched recursively) whose coordinator pid is
/// alive and which `accept` takes, with its contents.
pub fn newest_live_run(out: &Path, accept: impl Fn(&Value) -> bool) -> Option<(PathBuf, Value)> {
    let mut best: Option<(SystemTime, PathBuf, Value)> = None;
    let mut stack = vec![out.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.file_name().is_none_or(|n| n != "run.json") {
                continue;
            }
            let Some(v) = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            else {
                continue;
            };
            let pid = v["pid"].as_u64().unwrap_or(0);
            let live = pid > 0 && Path::new(&format!("/proc/{pid}")).exists();
            let mtime = e
                .metadata()
                .and_then(|m| m.modified())
                .unwrap_or(UNIX_EPOCH);
            if live && accept(&v) && best.as_ref().is_none_or(|b| mtime > b.0) {
                best = Some((mtime, path, v));
            }
        }
    }
    best.map(|(_, p, v)| (p, v))
}
