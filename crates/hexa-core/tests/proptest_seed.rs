//! `cargo test` tries the same proptest cases on every run and machine: the seed is fixed in
//! .cargo/config.toml (`make fuzz` sets random ones through `PROPTEST_RNG_SEED`).

use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngSeed, TestRunner};

#[test]
fn proptest_draws_from_a_fixed_seed() {
    let config = Config::default();
    assert!(
        matches!(config.rng_seed, RngSeed::Fixed(_)),
        "proptest's seed is {} (PROPTEST_RNG_SEED unset: see .cargo/config.toml)",
        config.rng_seed
    );
    let draws = || {
        let mut runner = TestRunner::new(Config::default());
        (0..20)
            .map(|_| (0..u64::MAX).new_tree(&mut runner).unwrap().current())
            .collect::<Vec<u64>>()
    };
    let first = draws();
    assert_eq!(draws(), first);
    assert!(first.windows(2).any(|w| w[0] != w[1]));
}
