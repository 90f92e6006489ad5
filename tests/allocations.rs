//! No heap allocation in the derivative loop: the model code linked statically into this test
//! binary (a host's counting allocator cannot see the allocator of a plugin library, which is
//! the library's own), driven by the host exactly as the plugins are.
//!
//! - Every model-graph evaluation after the first allocates nothing, and so does every
//!   integrator step (six stage evaluations, the dense output) after the first.
//! - A whole flight allocates the same at its model's tolerances and step limit and at
//!   tolerances a hundred times tighter and a quarter of the largest step, with several times
//!   the steps: nothing per accepted step (phase conditions, output rows from the dense
//!   output, event location included).
//!
//! The counter is per thread: the test harness and the loader's background threads do not
//! disturb it.

#![allow(clippy::unwrap_used)]

use rts_host::engine::{Evaluator, System as EngineSystem};
use rts_host::integrator::{Dopri5, StepLimits, Stepper, Tolerances};
use rts_host::run::{prepare, run_in_memory, Prepared};
use rts_tests::{linked_registry, workspace_root};

#[global_allocator]
static ALLOCATOR: rts_host::alloc_count::CountingAllocator =
    rts_host::alloc_count::CountingAllocator;

use rts_host::alloc_count::allocations;

const CASES: &[&str] = &[
    "flight-models/nesc/case02_tumbling_brick.json",
    "flight-models/nesc/case06_sphere_ellipsoidal.json",
    "flight-models/nesc/case08_sphere_wind_shear.json",
    "tests/fixtures/separation_wgs84.json",
];

fn prepared(case: &str) -> Prepared {
    let reg = linked_registry();
    let flight = rts_host::config::load(&workspace_root().join(case)).unwrap();
    prepare(flight, reg).unwrap()
}

#[test]
fn evaluations_and_integrator_steps_after_the_first_do_not_allocate() {
    for case in CASES {
        let Prepared { flight, bodies, .. } = prepared(case);
        let (body, _) = bodies.into_iter().next().unwrap();
        let atol = body.atol.clone();
        let mut ev = Evaluator::new(body);
        let n = ev.body.n_states;
        let (mut y, mut dydt) = (vec![0.0; n], vec![0.0; n]);
        let t0 = flight.model.start_time;
        ev.states_from_store(&mut y);
        ev.initialise(t0, &mut y, &mut dydt).unwrap();
        ev.evaluate(t0, &y, &mut dydt).unwrap();

        let before = allocations();
        for k in 0..1000 {
            ev.evaluate(t0 + 1e-3 * f64::from(k), &y, &mut dydt)
                .unwrap();
        }
        assert_eq!(
            allocations() - before,
            0,
            "{case}: 1000 evaluations allocated"
        );

        let mut stepper = Dopri5::new(
            n,
            Tolerances {
                rtol: flight.model.integrator.rtol.unwrap_or(1e-6),
                atol,
            },
            StepLimits {
                h_init: None,
                h_min: 1e-12,
                h_max: flight.model.integrator.h_max.unwrap_or(f64::INFINITY),
                max_steps: 1_000_000,
            },
        )
        .unwrap();
        let mut sys = EngineSystem::new(&mut ev);
        stepper.start(&mut sys, t0, &y).unwrap();
        // 10 s of flight, inside every model's domain (a non-finite trial point would
        // report an error message).
        let t_end = t0 + 10.0;
        let mut t = stepper.step(&mut sys, t_end).unwrap();
        let first = stepper.stats();
        let before = allocations();
        while t < t_end {
            t = stepper.step(&mut sys, t_end).unwrap();
            stepper.dense(0.5 * (stepper.t_prev() + t), &mut y);
        }
        let allocated = allocations() - before;
        let stats = stepper.stats();
        assert_eq!(stats.non_finite, 0, "{case}");
        assert!(stats.steps > first.steps + 10, "{case}: {stats:?}");
        assert_eq!(
            allocated,
            0,
            "{case}: {} steps ({} evaluations) allocated",
            stats.steps - first.steps,
            stats.evaluations - first.evaluations
        );
    }
}

#[test]
fn a_flight_allocates_nothing_per_step() {
    // One flight first: per-process caches (the CPU model of the provenance record) fill
    // once, at the first flight, and would count against the first tolerance.
    run_in_memory(prepared(CASES[0]));
    for case in CASES {
        let mut counts = Vec::new();
        for (divide, h_divide) in [(1.0, 1.0), (10.0, 2.0), (100.0, 4.0)] {
            let mut p = prepared(case);
            let i = &mut p.flight.model.integrator;
            i.rtol = Some(i.rtol.unwrap_or(1e-6) / divide);
            i.h_max = Some(i.h_max.unwrap_or(1.0) / h_divide);
            for v in i.atol.values_mut() {
                *v /= divide;
            }
            for (body, _) in &mut p.bodies {
                for a in &mut body.atol {
                    *a /= divide;
                }
                for phase in &mut body.phases {
                    phase.h_max = phase.h_max.map(|h| h / h_divide);
                }
            }
            let before = allocations();
            let summary = run_in_memory(p);
            let allocated = allocations() - before;
            for b in &summary.bodies {
                assert_eq!(b.status, "completed", "{case}: {:?}", b.error);
            }
            let sum = |f: fn(&rts_host::integrator::Stats) -> u64| {
                summary.bodies.iter().map(|b| f(&b.stats)).sum::<u64>()
            };
            counts.push((
                allocated,
                sum(|s| s.steps),
                sum(|s| s.rejected),
                sum(|s| s.non_finite),
            ));
        }
        eprintln!("{case}: allocations, steps, rejected, non-finite: {counts:?}");
        let (a0, s0, _, nf0) = counts[0];
        let (a2, s2, _, nf2) = counts[2];
        assert!(s2 > 2 * s0, "{case}: {counts:?}");
        // Non-finite trial points report an error (a message) that rejects the step: those
        // are the only allocations a step may make.
        assert!(
            a2 <= a0 + (nf2 + nf0) * 16,
            "{case}: allocations, steps, rejected, non-finite per tolerance: {counts:?}"
        );
        if nf0 == 0 && nf2 == 0 {
            assert_eq!(a2, a0, "{case}: {counts:?}");
        }
    }
}
