//! Properties that hold for any input: every config the loader accepts
//! either is refused at placement with a clear error or runs without
//! panicking, and the run keeps its invariants (no overlap, ledger closed,
//! P_x exactly zero in a periodic channel).

use granconv::engine::{RunError, Simulation, Stop};
use granconv::io::config::Config;
use proptest::prelude::*;

fn any_overrides() -> impl Strategy<Value = Vec<String>> {
    (
        1i64..400,
        0.01f64..0.85,
        0.2f64..4.0,
        0.0f64..5.0,
        prop::bool::ANY,
        prop::bool::ANY,
        prop::bool::ANY,
        0.0f64..0.5,
        prop::bool::ANY,
        prop_oneof![Just(0.0), 1e-6f64..1e-2],
        0.05f64..3.0,
        1u64..1000,
    )
        .prop_map(|(n, phi, aspect, fr, bottom, top, periodic, q, pairs, tc, shell, seed)| {
            vec![
                format!("system.n={n}"),
                format!("system.area_fraction={phi}"),
                format!("system.aspect_ratio={aspect}"),
                format!("system.froude={fr}"),
                format!("walls.bottom={}", if bottom { "thermal" } else { "elastic" }),
                format!("walls.top={}", if top { "thermal" } else { "elastic" }),
                format!("walls.sides={}", if periodic { "periodic" } else { "elastic" }),
                format!("collisions.q={q}"),
                format!("collisions.pairs={pairs}"),
                format!("collisions.tc={tc}"),
                format!("engine.shell={shell}"),
                format!("run.seed={seed}"),
                "measure.grid=[1, 1]".into(),
                "measure.circulation_grid=[2, 2]".into(),
                "measure.correlation_grid=[1, 1]".into(),
            ]
        })
}

/// A case proptest found: three disks in a box 2.2σ high hop on the floor
/// with no other event between two floor contacts. The calendar's walk over
/// an empty turn of its ring jumped to the earliest overflow entry past an
/// entry the overflow had just spilled into the ring, so a floor contact
/// was served a ring period late, under the floor (ledger error 0.06).
#[test]
fn a_tiny_box_of_hopping_disks_serves_every_floor_contact_on_time() {
    let sets: Vec<String> = [
        "system.n=3",
        "system.area_fraction=0.14313136917845964",
        "system.aspect_ratio=3.517389917539667",
        "system.froude=1.669171910502652",
        "walls.sides=elastic",
        "collisions.q=0.2548400664438257",
        "engine.shell=2.790738141298483",
        "run.seed=97",
        "measure.grid=[1, 1]",
        "measure.circulation_grid=[2, 2]",
        "measure.correlation_grid=[1, 1]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let config = Config::from_toml("", "regression", &sets).unwrap();
    let mut sim = Simulation::new(config.resolve().params).unwrap();
    for k in 1..=20u64 {
        sim.run(Stop::Events(500 * k), &mut ()).unwrap();
        assert!(sim.ledger_error() < 1e-9, "after {} events: ledger {}", 500 * k, sim.ledger_error());
        for i in 0..3 {
            assert!(sim.state_at(i, sim.time()).y >= 0.5 - 1e-9, "disk {i} under the floor");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn any_accepted_config_runs_a_few_thousand_events_keeping_its_invariants(sets in any_overrides()) {
        let Ok(config) = Config::from_toml("", "property", &sets) else { return Ok(()) };
        let params = config.resolve().params;
        let periodic = params.sides == granconv::boundary::SideWalls::Periodic;
        let pairs = params.pair_collisions;
        let Ok(mut sim) = Simulation::new(params) else { return Ok(()) };
        match sim.run(Stop::Events(20_000), &mut ()) {
            Ok(()) | Err(RunError::NoEvents(_)) => {}
        }
        // (with pair collisions off, disks pass through each other)
        if pairs && sim.n() > 1 {
            prop_assert!(sim.min_distance() > 1.0 - 1e-9, "overlap: {}", sim.min_distance());
        }
        prop_assert!(sim.ledger_error() < 1e-9, "ledger {}", sim.ledger_error());
        if periodic {
            prop_assert_eq!(sim.momentum_x_exact(), 0);
        }
    }

    #[test]
    fn config_text_never_panics_the_loader(text in ".{0,200}") {
        let _ = Config::from_toml(&text, "fuzz", &[]);
    }

    #[test]
    fn checkpoint_bytes_never_panic_the_reader(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let mut with_magic = b"GRANCKPT".to_vec();
        with_magic.extend_from_slice(&bytes);
        let _ = granconv::io::checkpoint::decode(&bytes, "fuzz");
        let _ = granconv::io::checkpoint::decode(&with_magic, "fuzz");
    }
}
