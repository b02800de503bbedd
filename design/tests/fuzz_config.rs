//! No panic on any input (issue 8, item 5): the scenario loader (`Swarm::from_toml`:
//! TOML parsing, validation, the design) fed arbitrary strings and mutated copies of
//! the paper's two scenario files (lines deleted, duplicated or swapped, numbers
//! replaced by edge values — zero, negative, huge, NaN, infinite — and truncations)
//! returns `Ok` or an error naming the problem, never panics. Bounded case counts:
//! a mutation that still validates runs the whole design, so these stay few.

use design::config::Swarm;
use proptest::prelude::*;

fn cases(n: u32) -> ProptestConfig {
    ProptestConfig {
        cases: n,
        max_shrink_iters: 100,
        ..ProptestConfig::default()
    }
}

const CASE1: &str = include_str!("../../configs/case1-state.toml");
const CASE2: &str = include_str!("../../configs/case2-output.toml");

/// Values a number in the file may be replaced with.
const EDGE_VALUES: [&str; 16] = [
    "0",
    "-1",
    "1",
    "2",
    "0.0",
    "-0.0",
    "1e-300",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "100000",
    "4294967297",
    "18446744073709551615",
    "\"x\"",
];

/// One mutation of a scenario file.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    /// The `nth` number of the file (counting over all of it) becomes `EDGE_VALUES[v]`.
    ReplaceNumber {
        nth: usize,
        v: usize,
    },
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => any::<usize>().prop_map(Mutation::DeleteLine),
        1 => any::<usize>().prop_map(Mutation::DuplicateLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        // Numbers are the most interesting: weigh them up.
        4 => (any::<usize>(), 0..EDGE_VALUES.len())
            .prop_map(|(nth, v)| Mutation::ReplaceNumber { nth, v }),
        1 => any::<usize>().prop_map(Mutation::Truncate),
    ]
}

/// Byte ranges of the numbers in `text` (maximal runs of digits, '.', 'e', '-', '+'
/// that start with a digit or '-').
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_word {
            let start = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'-' | b'+'))
            {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    let n = lines.len().max(1);
    match m {
        Mutation::DeleteLine(i) if !lines.is_empty() => {
            lines.remove(i % n);
        }
        Mutation::DuplicateLine(i) if !lines.is_empty() => {
            let l = lines[i % n];
            lines.insert(i % n, l);
        }
        Mutation::SwapLines(a, b) if !lines.is_empty() => lines.swap(a % n, b % n),
        Mutation::ReplaceNumber { nth, v } => {
            let nums = numbers(text);
            if nums.is_empty() {
                return text.to_owned();
            }
            let (s, e) = nums[nth % nums.len()];
            return format!("{}{}{}", &text[..s], EDGE_VALUES[*v], &text[e..]);
        }
        Mutation::Truncate(at) => {
            let mut cut = at % (text.len() + 1);
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            return text[..cut].to_owned();
        }
        _ => {}
    }
    lines.join("\n") + "\n"
}

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn mutated_scenarios_never_panic(
        case2 in any::<bool>(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let mut text = (if case2 { CASE2 } else { CASE1 }).to_owned();
        for m in &mutations {
            text = apply(&text, m);
        }
        if let Ok(swarm) = Swarm::from_toml(&text, "fuzz") {
            // What validates is usable: every agent's slice passes its own check.
            for i in 0..swarm.n {
                prop_assert!(design::slice_of(&swarm, i).check().is_ok());
            }
        }
    }
}

proptest! {
    #![proptest_config(cases(300))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        let _ = Swarm::from_toml(&text, "fuzz");
    }

    #[test]
    fn toml_like_text_never_panics(
        text in "(\\[[a-z]{1,10}\\]\n|[a-zA-Z_]{1,8} = (-?[0-9]{1,4}(\\.[0-9]{1,3})?|\\[\\[[0-9., -]{0,20}\\]\\]|\"[a-z]{0,6}\")\n){0,12}",
    ) {
        let _ = Swarm::from_toml(&text, "fuzz");
    }
}

#[test]
fn the_seeds_load() {
    assert!(Swarm::from_toml(CASE1, "case1").is_ok());
    assert!(Swarm::from_toml(CASE2, "case2").is_ok());
    assert!(numbers("a = [1.5, -2e3]\nb2 = 7").len() == 3);
}
