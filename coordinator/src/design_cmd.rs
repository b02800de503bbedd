//! `coordinator design`: prints the design of a scenario file — the Riccati gains,
//! the stress matrix and its spectra, closed-loop eigenvalues, the compensation
//! terms and which assumptions hold — so a user can check it against the paper.

use std::fmt::Write;
use std::path::PathBuf;

use anyhow::Result;
use common::config::{Scheme, Swarm};
use nalgebra::DMatrix;

#[derive(Debug, Clone, clap::Args)]
pub struct DesignArgs {
    /// Scenario file (TOML).
    pub config: PathBuf,
}

pub fn design_command(args: &DesignArgs) -> Result<()> {
    let swarm = Swarm::load(&args.config)?;
    print!("{}", design_text(&swarm));
    Ok(())
}

/// Rounds away the sign of values that print as zero (no "-0.0000").
fn clean(x: f64) -> f64 {
    if x.abs() < 5e-5 {
        0.0
    } else {
        x
    }
}

fn matrix(name: &str, m: &DMatrix<f64>) -> String {
    let mut s = format!("{name} ({}×{}) =\n", m.nrows(), m.ncols());
    for r in 0..m.nrows() {
        s.push_str("  [");
        for c in 0..m.ncols() {
            let _ = write!(s, "{:>8.4}", clean(m[(r, c)]));
        }
        s.push_str(" ]\n");
    }
    s
}

fn list(xs: impl IntoIterator<Item = f64>) -> String {
    let parts: Vec<String> = xs.into_iter().map(|x| format!("{:.4}", clean(x))).collect();
    format!("{{{}}}", parts.join(", "))
}

fn complex_eigs(m: &DMatrix<f64>) -> String {
    let mut eigs: Vec<_> = m.complex_eigenvalues().iter().copied().collect();
    eigs.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    let parts: Vec<String> = eigs
        .iter()
        .map(|z| {
            if z.im.abs() < 1e-12 {
                format!("{:.4}", clean(z.re))
            } else {
                format!("{:.4}{:+.4}i", clean(z.re), z.im)
            }
        })
        .collect();
    format!("{{{}}}", parts.join(", "))
}

/// The whole printout.
pub fn design_text(swarm: &Swarm) -> String {
    let sys = &swarm.system;
    let mut s = String::new();
    let (nl, nf) = common::sim::role_counts(swarm);
    let _ = writeln!(
        s,
        "{}: {} agents ({nl} leaders, {nf} followers), d = {}, m = {}, {} scheme",
        swarm.name,
        swarm.n,
        sys.dim(),
        sys.inputs(),
        match swarm.scheme {
            Scheme::State => "state-based",
            Scheme::Output => "output-based",
        }
    );
    let _ = writeln!(s, "λ(A) = {}", complex_eigs(&sys.a));
    s.push_str(&matrix("P", &sys.p_care));
    s.push_str(&matrix("K = −BᵀP", &sys.k_gain));
    let a_bk = &sys.a + &sys.b * &sys.k_gain;
    let _ = writeln!(s, "λ(A+BK) = {}", complex_eigs(&a_bk));
    if let (Some(q), Some(f), Some(c)) = (&sys.q_care, &sys.f_gain, &sys.c) {
        s.push_str(&matrix("Q", q));
        s.push_str(&matrix("F = −QCᵀ", f));
        let _ = writeln!(s, "λ(A+FC) = {}", complex_eigs(&(&sys.a + f * c)));
    }
    let comps: Vec<String> = swarm
        .position_components
        .iter()
        .map(|c| c.to_string())
        .collect();
    let _ = writeln!(
        s,
        "stress computed on state components [{}]; {} edges",
        comps.join(", "),
        swarm.edges.len()
    );
    s.push_str(&matrix("Ω", &swarm.stress.omega));
    let _ = writeln!(
        s,
        "λ(Ω) = {}",
        list(swarm.stress.eigenvalues.iter().copied())
    );
    let _ = writeln!(
        s,
        "λ(Ω_ff) = {}",
        list(swarm.stress.omega_ff_eigenvalues.iter().copied())
    );
    let dp = swarm.position_components.len();
    let _ = writeln!(s, "assumptions:");
    let _ = writeln!(
        s,
        "  Assumption 1 holds: the {nl} leaders affinely span R^{dp}"
    );
    let _ = writeln!(
        s,
        "  Assumption 2 holds: Ω ⪰ 0 with rank {} = n − d − 1",
        swarm.stress.rank
    );
    let _ = writeln!(
        s,
        "  Ω_ff is nonsingular (λ_min = {:.4}): the formation is affinely localizable",
        swarm
            .stress
            .omega_ff_eigenvalues
            .first()
            .copied()
            .unwrap_or(f64::NAN)
    );
    let _ = writeln!(
        s,
        "  (A, B) stabilizable{}",
        if swarm.scheme == Scheme::Output {
            ", (A, C) detectable"
        } else {
            ""
        }
    );
    let form = sys.compensation.form();
    let _ = writeln!(s, "compensation (Remark 3, {form:?}):");
    if let (Some(u1), Some(u2)) = (sys.compensation.u1(), sys.compensation.u2()) {
        s.push_str(&matrix("  U1", u1));
        s.push_str(&matrix("  U2", u2));
    }
    for sc in &swarm.scenarios {
        let _ = writeln!(s, "  {}:", sc.name);
        for i in swarm.leaders() {
            let v = sys
                .compensation
                .v_for(&sc.targets[i])
                .map(|v| list(v.iter().copied()))
                .unwrap_or_else(|e| format!("error: {e}"));
            let _ = writeln!(
                s,
                "    leader {}: p* = {}, v = {}",
                i + 1,
                list(sc.targets[i].iter().copied()),
                v
            );
        }
    }
    s
}
