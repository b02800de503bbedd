//! `run --plant-cmd`: one external plant process per agent (docs/plant.md), started
//! from the user's template and, like the agents, killed and reaped whatever way the
//! plan ends.
//!
//! Why this exists: a user's simulator or robot bridge is a command line of theirs;
//! the coordinator only fills in where and for whom it runs. The template goes through
//! `sh -c 'exec …'` (so the plant is the child itself, and killing it kills the plant)
//! with `{endpoint}` (the router the agents use), `{run}` (the run id), `{agent}`
//! (the 1-based id), `{config}` (the scenario file, absolute) and `{initial}` (the
//! agent's resolved initial state p(0), comma-separated, shortest round-trip
//! decimals) replaced; its output goes to `logs/plant-<id>.log`. Each plant leads a
//! process group, killed whole at the end: nothing a plant started outlives the run.

use std::fs;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};

use anyhow::{Context, Result};

/// Where and for which run the plants are started.
#[derive(Debug, Clone, Copy)]
pub struct PlantContext<'a> {
    pub endpoint: &'a str,
    pub run_id: &'a str,
    pub config: &'a Path,
    /// The scenario's output directory (logs go to `DIR/logs`).
    pub dir: &'a Path,
}

/// The plant processes of one plan; dropping it kills and reaps them.
pub struct Plants {
    children: Vec<(usize, Child)>,
}

/// The template with its placeholders filled for agent `id` at `initial`.
pub fn expand(template: &str, ctx: &PlantContext<'_>, id: usize, initial: &[f64]) -> String {
    let initial: Vec<String> = initial.iter().map(|v| format!("{v:?}")).collect();
    template
        .replace("{endpoint}", ctx.endpoint)
        .replace("{run}", ctx.run_id)
        .replace("{agent}", &id.to_string())
        .replace("{config}", &ctx.config.display().to_string())
        .replace("{initial}", &initial.join(","))
}

impl Plants {
    /// Starts one plant per agent (`initial[i]` is agent i + 1's p(0)); on a failure
    /// the ones already started are killed.
    pub fn spawn(template: &str, ctx: &PlantContext<'_>, initial: &[Vec<f64>]) -> Result<Plants> {
        let logs = ctx.dir.join("logs");
        fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
        let mut plants = Plants {
            children: Vec::with_capacity(initial.len()),
        };
        for (i, p0) in initial.iter().enumerate() {
            let id = i + 1;
            let line = expand(template, ctx, id, p0);
            let log_path = logs.join(format!("plant-{id}.log"));
            let log = fs::File::create(&log_path)
                .with_context(|| format!("creating {}", log_path.display()))?;
            let child = Command::new("sh")
                .arg("-c")
                .arg(format!("exec {line}"))
                .stdin(Stdio::null())
                .stdout(Stdio::from(log.try_clone()?))
                .stderr(Stdio::from(log))
                .process_group(0)
                .spawn()
                .with_context(|| format!("starting agent {id}'s plant: sh -c {line:?}"))?;
            plants.children.push((id, child));
        }
        Ok(plants)
    }

    /// Pids of the plants, in agent order.
    pub fn pids(&self) -> Vec<u32> {
        self.children.iter().map(|(_, c)| c.id()).collect()
    }
}

impl Drop for Plants {
    fn drop(&mut self) {
        for (id, child) in &mut self.children {
            // The plant leads a process group of its own: whatever it started (a
            // wrapper's simulator, a bridge's helpers) goes with it, even if the
            // plant itself has already exited.
            if let Ok(pgid) = libc::pid_t::try_from(child.id()) {
                // SAFETY: killpg only sends a signal; ESRCH (group gone) is harmless.
                unsafe { libc::killpg(pgid, libc::SIGKILL) };
            }
            if let Ok(None) = child.try_wait() {
                let _ = child.kill();
            }
            if let Err(e) = child.wait() {
                tracing::warn!("reaping agent {id}'s plant: {e}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_filled() {
        let ctx = PlantContext {
            endpoint: "tcp/127.0.0.1:7447",
            run_id: "r1",
            config: Path::new("/x/case.toml"),
            dir: Path::new("/tmp"),
        };
        assert_eq!(
            expand(
                "p {endpoint} {run} {agent} {config} {initial}",
                &ctx,
                3,
                &[1.0, -0.5]
            ),
            "p tcp/127.0.0.1:7447 r1 3 /x/case.toml 1.0,-0.5"
        );
    }

    #[test]
    fn what_a_plant_started_goes_with_it() {
        let dir = tempfile::tempdir().expect("tempdir");
        let pid_file = dir.path().join("helper.pid");
        let ctx = PlantContext {
            endpoint: "tcp/127.0.0.1:7447",
            run_id: "r1",
            config: Path::new("/x/case.toml"),
            dir: dir.path(),
        };
        // A wrapper that leaves a helper of its own behind, then exits.
        let template = format!("sh -c 'sleep 600 & echo $! > {}'", pid_file.display());
        let plants = Plants::spawn(&template, &ctx, &[vec![0.0]]).expect("spawn");
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        let helper = loop {
            let text = std::fs::read_to_string(&pid_file).unwrap_or_default();
            if let Ok(pid) = text.trim().parse::<libc::pid_t>() {
                break pid;
            }
            assert!(std::time::Instant::now() < deadline, "no helper pid");
            std::thread::sleep(std::time::Duration::from_millis(10));
        };
        // SAFETY: signal 0 only checks that the process exists.
        let alive = |pid| unsafe { libc::kill(pid, 0) } == 0;
        assert!(alive(helper));
        drop(plants);
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        // The helper is not our child: once killed it may linger as a zombie until
        // init reaps it, so look at its state, not only its existence.
        let gone = || {
            !alive(helper)
                || std::fs::read_to_string(format!("/proc/{helper}/stat"))
                    .map(|s| s.split_whitespace().nth(2) == Some("Z"))
                    .unwrap_or(true)
        };
        while !gone() {
            assert!(
                std::time::Instant::now() < deadline,
                "the helper outlived its plant"
            );
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
}
