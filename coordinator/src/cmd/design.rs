//! `coordinator design`: prints the design of a scenario file — the Riccati gains,
//! the stress matrix and its spectra, closed-loop eigenvalues, the compensation
//! terms and which assumptions hold — so a user can check it against the paper.

use std::fmt::Write;
use std::path::PathBuf;

use anyhow::Result;
use design::config::{Scheme, Swarm};
use nalgebra::DMatrix;

/// Arguments of `coordinator design`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scenario file (TOML).
    pub config: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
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

/// Largest n whose Ω is printed as a matrix and whose spectra are listed in full.
const PRINT_MATRIX_MAX: usize = 12;

/// A number for the summary: fixed 4 decimals in [1e-3, 1e4), else scientific (so 4e-5
/// never prints as 0.0000); exact zeros as 0.
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        format!("{}", clean(x))
    } else if (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.3e}")
    }
}

fn num_list(xs: &[f64]) -> String {
    let parts: Vec<String> = xs.iter().map(|&x| num(x)).collect();
    format!("{{{}}}", parts.join(", "))
}

/// Ω and its spectra: the matrix and all eigenvalues for n ≤ [`PRINT_MATRIX_MAX`], else a
/// summary (the few smallest and largest eigenvalues of Ω and Ω_ff, λ_min(Ω_ff) and the
/// condition number of Ω_ff).
fn stress_text(stress: &design::StressDesign) -> String {
    let mut s = String::new();
    if stress.n() <= PRINT_MATRIX_MAX && stress.spectrum_complete {
        s.push_str(&matrix("Ω", &stress.omega()));
        let _ = writeln!(s, "λ(Ω) = {}", list(stress.eigenvalues.iter().copied()));
        let _ = writeln!(
            s,
            "λ(Ω_ff) = {}",
            list(stress.omega_ff_eigenvalues.iter().copied())
        );
        return s;
    }
    let few = design::stress::SPECTRUM_FEW;
    let _ = writeln!(
        s,
        "Ω: {}×{} with {} edge weights (matrix not printed for n > {PRINT_MATRIX_MAX})",
        stress.n(),
        stress.n(),
        stress.weights.len()
    );
    // (first `head`, last `few` of the rest) of an ascending list.
    let ends = |xs: &[f64], head: usize| {
        let head = head.min(xs.len());
        let tail = few.min(xs.len() - head);
        (xs[..head].to_vec(), xs[xs.len() - tail..].to_vec())
    };
    let trivial = stress.n().saturating_sub(stress.rank);
    let (small, large) = ends(&stress.eigenvalues, trivial + few);
    let _ = writeln!(s, "λ(Ω) smallest = {}", num_list(&small));
    let _ = writeln!(s, "λ(Ω) largest = {}", num_list(&large));
    let (small_ff, large_ff) = ends(&stress.omega_ff_eigenvalues, few);
    let _ = writeln!(s, "λ(Ω_ff) smallest = {}", num_list(&small_ff));
    let _ = writeln!(s, "λ(Ω_ff) largest = {}", num_list(&large_ff));
    let _ = writeln!(
        s,
        "λ_min(Ω_ff) = {}, λ_max(Ω) = {}, cond(Ω_ff) = λ_max/λ_min = {}",
        num(stress.omega_ff_min().unwrap_or(f64::NAN)),
        num(stress.lambda_max()),
        num(stress.omega_ff_condition().unwrap_or(f64::NAN))
    );
    s
}

/// The stress's conditioning and scale, the slowest mode, the hops from the leaders
/// and the warnings: whether and how fast this design can form.
fn forming_text(swarm: &Swarm) -> String {
    let mut s = String::new();
    if let Some(c) = &swarm.stress.conditioning {
        let _ = writeln!(
            s,
            "conditioned stress: cond(Ω_ff) {} with equal weights → {} after {} iterations ({} clique terms, {} neighbourhood terms)",
            num(c.initial_condition),
            num(c.condition),
            c.iterations,
            c.clique_terms,
            c.neighbourhood_terms
        );
    }
    let sc = &swarm.stress_scale;
    let _ = writeln!(
        s,
        "stress scale s = {} ({}); admissible s ≤ {} (dt·s·λ_max(Ω_ff)·max dᵢ ≤ 1), stability limit s < {} (< 2)",
        num(sc.scale),
        if sc.auto {
            "auto: the largest admissible"
        } else {
            "formation.stress_scale"
        },
        num(sc.admissible),
        num(sc.limit)
    );
    let _ = writeln!(
        s,
        "  max dᵢ estimated d₀ + s·G = {} (G = {}), so dt·s·λ_max(Ω_ff)·max dᵢ ≈ {:.2}",
        num(sc.d_max),
        num(sc.growth),
        sc.q
    );
    let modes = swarm.modes();
    let mut rates = vec![format!("A + BK {}/s", num(modes.state))];
    if let Some(r) = modes.estimator {
        rates.insert(0, format!("estimator d₀·λ_min(Ω_ff) = {}/s", num(r)));
    }
    if let Some(r) = modes.observer {
        rates.push(format!("observer A + FC {}/s", num(r)));
    }
    let _ = writeln!(
        s,
        "slowest mode: {} s, {} (rates: {})",
        num(modes.time_constant_s()),
        modes.limited_by(),
        rates.join(", ")
    );
    let all_hops = swarm.hops_to_leaders();
    let hops: Vec<usize> = swarm.followers().filter_map(|i| all_hops[i]).collect();
    if !hops.is_empty() {
        let far = hops.iter().copied().max().unwrap_or(0);
        let mean = hops.iter().sum::<usize>() as f64 / hops.len() as f64;
        let _ = writeln!(
            s,
            "hops from a follower to its nearest leader: at most {far}, mean {mean:.2}"
        );
    }
    for w in swarm.warnings(swarm.duration) {
        let _ = writeln!(s, "warning: {w}");
    }
    s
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
    let nl = swarm.leaders().count();
    let nf = swarm.n - nl;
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
    s.push_str(&stress_text(&swarm.stress));
    s.push_str(&forming_text(swarm));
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
        "  Ω_ff is nonsingular (λ_min = {}): the formation is affinely localizable",
        num(swarm.stress.omega_ff_min().unwrap_or(f64::NAN))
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
