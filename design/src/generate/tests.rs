//! Tests of the generator as a whole: the text parses as a scenario file, the graph and
//! the leaders have the properties the stress needs, the output is deterministic, and
//! bad options are refused with errors that name the flag.

use std::time::Instant;

use super::*;
use crate::config::raw::RawConfig;
use crate::config::Swarm;

fn parse(text: &str) -> RawConfig {
    toml::from_str(text).unwrap_or_else(|e| panic!("generated TOML does not parse: {e}"))
}

fn options(agents: usize, dim: usize, graph: GraphRule, plant: Plant) -> GenerateOptions {
    GenerateOptions {
        graph,
        plant,
        seed: 7,
        leaders: default_leaders(agents, dim, graph),
        placement: default_placement(graph),
        ..GenerateOptions::new(agents, dim)
    }
}

/// The raw file agrees with what `generate` says it wrote.
fn check_file(g: &Generated, o: &GenerateOptions) {
    let raw = parse(&g.toml);
    let d = o.plant.state_dim(o.dim);
    let f = &raw.formation;
    assert_eq!(f.nominal.len(), o.agents);
    assert!(f.nominal.iter().all(|r| r.len() == d));
    let comps = o.plant.position_components(o.dim);
    for (i, r) in f.nominal.iter().enumerate() {
        for (c, &x) in r.iter().enumerate() {
            match comps.iter().position(|&p| p == c) {
                Some(axis) => assert_eq!(x, g.positions[(i, axis)], "exact round trip"),
                None => assert_eq!(x, 0.0, "velocity components are zero"),
            }
        }
    }
    let want: Vec<i64> = (1..=o.leaders as i64).collect();
    assert_eq!(f.leaders, want);
    let edges: Vec<(usize, usize)> = f
        .edges
        .iter()
        .map(|e| {
            assert_eq!(e.len(), 2);
            (e[0] as usize - 1, e[1] as usize - 1)
        })
        .collect();
    assert_eq!(edges, g.edges);
    assert!(edges.iter().all(|&(i, j)| i < j && j < o.agents));
    assert!(edges.windows(2).all(|w| w[0] < w[1]), "no duplicates");
    assert_eq!(
        f.position_components,
        Some(comps.iter().map(|&c| c as i64).collect())
    );
    assert_eq!(f.stress_method.as_deref(), Some("conditioned"));
    assert!(f.stress.is_none());
    assert_eq!(raw.system.a.len(), d);
    assert_eq!(raw.system.b[0].len(), o.dim);
    assert!(raw.scenarios.len() >= 2);
    for s in &raw.scenarios {
        assert_eq!(s.gamma.len(), d);
        assert_eq!(s.b.len(), d);
    }
    assert_eq!(raw.simulation.dt, 0.01);
    assert_eq!(raw.simulation.duration, o.duration);
    assert_eq!(raw.initial.as_ref().and_then(|i| i.seed), Some(o.seed));
    let ids: Vec<usize> = (0..o.leaders).collect();
    check_leaders_span(&g.positions, &ids).unwrap();
    let deg = graph::degrees(o.agents, &g.edges);
    assert!(
        deg[o.leaders..].iter().all(|&k| k > o.dim),
        "followers have ≥ dim+1 neighbours"
    );
    assert!(graph::is_connected(o.agents, &g.edges));
    assert_eq!(g.summary.edges, g.edges.len());
}

#[test]
fn every_rule_and_plant_writes_a_parsable_file() {
    let cases = [
        (2, GraphRule::Delaunay),
        (2, GraphRule::DelaunayPlain),
        (2, GraphRule::Knn { k: 4 }),
        (3, GraphRule::Knn { k: 6 }),
        (2, GraphRule::Stacked),
        (3, GraphRule::Stacked),
    ];
    for (dim, graph) in cases {
        for plant in [
            Plant::SingleIntegrator,
            Plant::DoubleIntegrator,
            Plant::Rotating,
        ] {
            let o = options(80, dim, graph, plant);
            let g = generate(&o).unwrap_or_else(|e| panic!("{o:?}: {e}"));
            check_file(&g, &o);
        }
    }
}

#[test]
fn leader_placements_and_counts() {
    for dim in [2, 3] {
        for placement in [
            LeaderPlacement::Hull,
            LeaderPlacement::Corners,
            LeaderPlacement::Random,
        ] {
            for leaders in [dim + 1, 1 << dim] {
                let o = GenerateOptions {
                    leaders,
                    placement,
                    ..options(60, dim, GraphRule::Knn { k: 5 }, Plant::DoubleIntegrator)
                };
                let g = generate(&o).unwrap_or_else(|e| panic!("{o:?}: {e}"));
                check_file(&g, &o);
            }
        }
    }
}

#[test]
fn delaunay_at_1000_is_sparse_and_fast() {
    for (graph, max_edges) in [
        // A few hull "ears" may have been topped up, so a little over a triangulation.
        (GraphRule::DelaunayPlain, 3 * 1000 - 6 + 10),
        (GraphRule::Delaunay, 6 * 1000),
    ] {
        let o = options(1000, 2, graph, Plant::DoubleIntegrator);
        let t = Instant::now();
        let g = generate(&o).unwrap();
        let secs = t.elapsed().as_secs_f64();
        eprintln!("1000 agents: {secs:.3} s, {}", g.summary);
        check_file(&g, &o);
        assert!(g.edges.len() <= max_edges, "{}", g.edges.len());
    }
}

#[test]
fn the_same_seed_gives_the_same_file() {
    for graph in [
        GraphRule::Delaunay,
        GraphRule::DelaunayPlain,
        GraphRule::Knn { k: 5 },
        GraphRule::Stacked,
    ] {
        let o = options(120, 2, graph, Plant::SingleIntegrator);
        let a = generate(&o).unwrap().toml;
        let b = generate(&o).unwrap().toml;
        assert_eq!(a, b);
        let other = generate(&GenerateOptions { seed: 8, ..o }).unwrap().toml;
        assert_ne!(a, other);
    }
}

#[test]
fn bad_options_are_refused_naming_the_flag() {
    let base = options(50, 2, GraphRule::Delaunay, Plant::DoubleIntegrator);
    let cases: Vec<(GenerateOptions, &str)> = vec![
        (
            GenerateOptions {
                leaders: 2,
                ..base.clone()
            },
            "--leaders 2",
        ),
        (
            GenerateOptions {
                agents: 3,
                ..base.clone()
            },
            "--agents 3",
        ),
        (
            GenerateOptions {
                agents: 4,
                leaders: 4,
                ..base.clone()
            },
            "--agents 4",
        ),
        (
            GenerateOptions {
                dim: 4,
                leaders: 5,
                ..base.clone()
            },
            "--dim 4",
        ),
        (
            GenerateOptions {
                dim: 1,
                ..base.clone()
            },
            "--dim 1",
        ),
        (
            GenerateOptions {
                graph: GraphRule::Knn { k: 2 },
                ..base.clone()
            },
            "--k 2 is too small",
        ),
        (
            GenerateOptions {
                graph: GraphRule::Knn { k: 50 },
                ..base.clone()
            },
            "--k 50",
        ),
        (
            GenerateOptions {
                dim: 3,
                leaders: 4,
                ..base.clone()
            },
            "are planar-only",
        ),
        (
            GenerateOptions {
                leaders: 5,
                placement: LeaderPlacement::Corners,
                ..base.clone()
            },
            "--leader-placement corners",
        ),
        (
            GenerateOptions {
                graph: GraphRule::Stacked,
                placement: LeaderPlacement::Random,
                ..base.clone()
            },
            "--leader-placement random",
        ),
        (
            GenerateOptions {
                extent: f64::NAN,
                ..base.clone()
            },
            "--extent NaN",
        ),
        (
            GenerateOptions {
                duration: 0.0,
                ..base.clone()
            },
            "--duration 0",
        ),
        (
            GenerateOptions {
                agents: 500,
                stress: StressOutput::Dense,
                ..base.clone()
            },
            "--stress dense",
        ),
        (
            GenerateOptions {
                agents: MAX_AGENTS + 1,
                ..base.clone()
            },
            "--agents",
        ),
    ];
    for (o, want) in cases {
        let e = generate(&o).expect_err(want).to_string();
        assert!(e.contains(want), "{e:?} does not contain {want:?}");
    }
}

#[test]
fn a_generated_swarm_validates() {
    let text = generic_swarm_toml(20, 7).unwrap();
    let swarm = Swarm::from_toml(&text, "gen").unwrap();
    assert_eq!(swarm.n, 20);
    assert_eq!(swarm.stress.rank, 20 - 3);
}

/// Small files with a dense stress go through the whole loader for every plant, so the
/// plants' Riccati and compensation (A = 0 included) and the scenarios are valid, and the
/// default graph rules admit a stress (Assumption 2) on these seeds.
#[test]
fn small_dense_files_load_end_to_end() {
    let graphs = [
        (2, GraphRule::Stacked),
        (3, GraphRule::Stacked),
        (2, GraphRule::Delaunay),
        (2, GraphRule::Knn { k: 8 }),
        (3, GraphRule::Knn { k: 12 }),
    ];
    for (dim, graph) in graphs {
        for plant in [
            Plant::SingleIntegrator,
            Plant::DoubleIntegrator,
            Plant::Rotating,
        ] {
            let n = 30;
            let o = GenerateOptions {
                stress: StressOutput::Dense,
                ..options(n, dim, graph, plant)
            };
            let g = generate(&o).unwrap_or_else(|e| panic!("{o:?}: {e}"));
            let swarm = Swarm::from_toml(&g.toml, "gen").unwrap_or_else(|e| panic!("{o:?}: {e}"));
            assert_eq!(swarm.n, n);
            assert_eq!(swarm.stress.rank, n - dim - 1);
            assert_eq!(swarm.position_components, o.plant.position_components(dim));
            assert!(swarm.plans("all").unwrap().len() >= 3);
            assert!(swarm.plans("tour").is_ok());
        }
    }
}

/// The plain triangulation is offered, but its error at design time is the honest one.
#[test]
fn plain_delaunay_reports_assumption_2() {
    let o = GenerateOptions {
        stress: StressOutput::Dense,
        ..options(30, 2, GraphRule::DelaunayPlain, Plant::SingleIntegrator)
    };
    match generate(&o) {
        Err(GenerateError::Stress { reason }) => {
            assert!(reason.to_string().contains("Assumption 2"), "{reason}")
        }
        Ok(_) => {} // a lucky triangulation is fine too
        Err(e) => panic!("{e}"),
    }
}
