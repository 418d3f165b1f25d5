//! Tests of the DEVS kernel (`torpl::devs`) on textbook models whose event
//! times are worked out by hand: generator-processor-transducer, ping-pong,
//! SELECT's tie-breaking, coupling checks, determinism and DEVStone's counts.

use torpl::devs::devstone::{self, Kind};
use torpl::devs::{Atomic, CoupledBuilder, CouplingError, Observer, Simulator};

/// The generator-processor-transducer of Zeigler's experimental frame.
#[derive(Clone, Copy, Debug)]
enum Gpt {
    /// Emits jobs 0, 1, .. `count`-1 at times 0, period, 2·period, ...
    Gen { period: f64, count: u32 },
    /// Serves one job at a time for `service` seconds; a job that arrives
    /// while it is busy is lost.
    Proc { service: f64 },
    /// Records (job, time) of arrivals and completions.
    Trans,
}

#[derive(Clone, Debug, PartialEq)]
enum GptState {
    Gen {
        next: u32,
        sigma: f64,
    },
    Proc {
        job: Option<u32>,
        sigma: f64,
    },
    Trans {
        clock: f64,
        arrived: Vec<(u32, f64)>,
        solved: Vec<(u32, f64)>,
    },
}

/// Outputs and inputs: a job id, tagged with who sent it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Job {
    Arrived(u32),
    Done(u32),
}

impl Atomic for Gpt {
    type X = Job;
    type Y = Job;
    type S = GptState;

    fn initial_state(&self) -> GptState {
        match self {
            Gpt::Gen { .. } => GptState::Gen {
                next: 0,
                sigma: 0.0,
            },
            Gpt::Proc { .. } => GptState::Proc {
                job: None,
                sigma: f64::INFINITY,
            },
            Gpt::Trans => GptState::Trans {
                clock: 0.0,
                arrived: vec![],
                solved: vec![],
            },
        }
    }

    fn delta_int(&self, s: &mut GptState) {
        match (self, s) {
            (Gpt::Gen { period, count }, GptState::Gen { next, sigma }) => {
                *next += 1;
                *sigma = if *next < *count {
                    *period
                } else {
                    f64::INFINITY
                };
            }
            (Gpt::Proc { .. }, GptState::Proc { job, sigma }) => {
                *job = None;
                *sigma = f64::INFINITY;
            }
            _ => {}
        }
    }

    fn delta_ext(&self, s: &mut GptState, e: f64, x: &Job) {
        match (self, s, *x) {
            (Gpt::Proc { service }, GptState::Proc { job, sigma }, Job::Arrived(n)) => {
                if job.is_none() {
                    *job = Some(n);
                    *sigma = *service;
                } else {
                    *sigma -= e;
                }
            }
            (
                Gpt::Trans,
                GptState::Trans {
                    clock,
                    arrived,
                    solved,
                },
                x,
            ) => {
                *clock += e;
                match x {
                    Job::Arrived(n) => arrived.push((n, *clock)),
                    Job::Done(n) => solved.push((n, *clock)),
                }
            }
            _ => {}
        }
    }

    fn lambda(&self, s: &GptState) -> Option<Job> {
        match s {
            GptState::Gen { next, .. } => Some(Job::Arrived(*next)),
            GptState::Proc { job, .. } => job.map(Job::Done),
            GptState::Trans { .. } => None,
        }
    }

    fn ta(&self, s: &GptState) -> f64 {
        match s {
            GptState::Gen { sigma, .. } | GptState::Proc { sigma, .. } => *sigma,
            GptState::Trans { .. } => f64::INFINITY,
        }
    }
}

/// Builds G -> P, G -> T, P -> T with the given SELECT order (by name).
fn gpt(
    period: f64,
    count: u32,
    service: f64,
    select: [&str; 3],
) -> Simulator<Gpt, impl Fn(usize, usize, &Job) -> Option<Job>> {
    let mut b = CoupledBuilder::new();
    let g = b.add("g", Gpt::Gen { period, count });
    let p = b.add("p", Gpt::Proc { service });
    let t = b.add("t", Gpt::Trans);
    b.influence(g, p).influence(g, t).influence(p, t);
    let index = |n: &str| match n {
        "g" => g,
        "p" => p,
        _ => t,
    };
    b.select_order(select.iter().map(|n| index(n)).collect());
    let model = b
        .build(|_: usize, _: usize, y: &Job| Some(*y))
        .expect("the GPT structure is valid");
    Simulator::new(model)
}

fn solved(sim: &Simulator<Gpt, impl Fn(usize, usize, &Job) -> Option<Job>>) -> Vec<(u32, f64)> {
    match sim.state(2) {
        GptState::Trans { solved, .. } => solved.clone(),
        other => panic!("component 2 is the transducer, got {other:?}"),
    }
}

#[test]
fn gpt_loses_jobs_that_arrive_while_busy_and_keeps_the_service_schedule() {
    // Jobs at 0, 3, 6, 9; service 5. Job 0: 0..5. Job 1 arrives at 3, busy: lost,
    // and the processor's remaining time goes from 5 to 2 (it still ends at 5).
    // Job 2: 6..11. Job 3 arrives at 9, busy: lost. So solved = (0, 5), (2, 11).
    let mut sim = gpt(3.0, 4, 5.0, ["g", "p", "t"]);
    let events = sim.run_until(f64::INFINITY, |_| false);
    assert_eq!(solved(&sim), vec![(0, 5.0), (2, 11.0)]);
    // 4 generator outputs + 2 completions.
    assert_eq!(events, 6);
    assert_eq!(sim.internal_transitions(), 6);
    // Each job reaches p and t (8), each completion reaches t (2).
    assert_eq!(sim.external_transitions(), 10);
    match sim.state(2) {
        GptState::Trans { arrived, .. } => {
            assert_eq!(arrived, &vec![(0, 0.0), (1, 3.0), (2, 6.0), (3, 9.0)]);
        }
        other => panic!("component 2 is the transducer, got {other:?}"),
    }
}

#[test]
fn select_decides_between_a_completion_and_an_arrival_at_the_same_time() {
    // Period 5 = service 5: at t = 5 job 0 ends and job 1 arrives together.
    // Processor first: job 0 ends, the free processor takes job 1 (5..10), and
    // at 10 likewise takes job 2 (10..15).
    let mut sim = gpt(5.0, 3, 5.0, ["p", "g", "t"]);
    sim.run_until(f64::INFINITY, |_| false);
    assert_eq!(solved(&sim), vec![(0, 5.0), (1, 10.0), (2, 15.0)]);
    // Generator first: job 1 arrives at 5 while job 0 is still in service (e =
    // t_a, allowed by eq. 7) and is lost; job 0 ends at 5; job 2 takes 10..15.
    let mut sim = gpt(5.0, 3, 5.0, ["g", "p", "t"]);
    sim.run_until(f64::INFINITY, |_| false);
    assert_eq!(solved(&sim), vec![(0, 5.0), (2, 15.0)]);
}

/// Ping-pong: a player that gets the ball keeps it `hold` seconds and returns it.
#[derive(Clone, Copy)]
struct Player {
    hold: f64,
    serves: bool,
}

impl Atomic for Player {
    type X = ();
    type Y = ();
    /// σ, and the number of hits so far.
    type S = (f64, u32);

    fn initial_state(&self) -> (f64, u32) {
        (
            if self.serves {
                self.hold
            } else {
                f64::INFINITY
            },
            0,
        )
    }
    fn delta_int(&self, s: &mut (f64, u32)) {
        *s = (f64::INFINITY, s.1 + 1);
    }
    fn delta_ext(&self, s: &mut (f64, u32), _e: f64, _x: &()) {
        s.0 = self.hold;
    }
    fn lambda(&self, _s: &(f64, u32)) -> Option<()> {
        Some(())
    }
    fn ta(&self, s: &(f64, u32)) -> f64 {
        s.0
    }
}

/// Records every hit's (time, player).
struct Hits(Vec<(f64, usize)>);

impl Observer<Player> for Hits {
    fn internal(&mut self, t: f64, i: usize, _y: Option<&()>, _s: &(f64, u32)) {
        self.0.push((t, i));
    }
}

fn ping_pong() -> Simulator<Player, impl Fn(usize, usize, &()) -> Option<()>, Hits> {
    let mut b = CoupledBuilder::new();
    let a = b.add(
        "a",
        Player {
            hold: 1.0,
            serves: true,
        },
    );
    let c = b.add(
        "b",
        Player {
            hold: 2.0,
            serves: false,
        },
    );
    b.influence(a, c).influence(c, a);
    let model = b
        .build(|_: usize, _: usize, _: &()| Some(()))
        .expect("ping-pong is valid");
    let states = vec![
        model.component(0).initial_state(),
        model.component(1).initial_state(),
    ];
    Simulator::with_states(model, states, Hits(Vec::new()))
}

#[test]
fn ping_pong_alternates_with_the_hand_computed_times() {
    // A hits at 1, B holds 2 and hits at 3, A at 4, B at 6, ...: A at 1 + 3k,
    // B at 3 + 3k. Up to and including t = 10: A 1, 4, 7, 10; B 3, 6, 9.
    let mut sim = ping_pong();
    sim.run_until(10.0, |_| false);
    let want = vec![
        (1.0, 0),
        (3.0, 1),
        (4.0, 0),
        (6.0, 1),
        (7.0, 0),
        (9.0, 1),
        (10.0, 0),
    ];
    assert_eq!(sim.observer().0, want);
    assert_eq!(sim.time(), 10.0);
    assert_eq!(sim.next_time(), 12.0);
    assert_eq!(sim.state(0).1, 4);
    assert_eq!(sim.state(1).1, 3);
}

#[test]
fn halt_stops_after_the_event_that_makes_it_true() {
    let mut sim = ping_pong();
    let n = sim.run_until(f64::INFINITY, |s| s.state(1).1 == 2);
    assert_eq!(n, 4);
    assert_eq!(sim.time(), 6.0);
}

/// Emits its own index once at t = 1; the recorder (index `n`) logs arrivals.
#[derive(Clone, Copy)]
enum Tick {
    Source(u32),
    Recorder,
}

impl Atomic for Tick {
    type X = u32;
    type Y = u32;
    type S = (f64, Vec<u32>);

    fn initial_state(&self) -> (f64, Vec<u32>) {
        match self {
            Tick::Source(_) => (1.0, vec![]),
            Tick::Recorder => (f64::INFINITY, vec![]),
        }
    }
    fn delta_int(&self, s: &mut (f64, Vec<u32>)) {
        s.0 = f64::INFINITY;
    }
    fn delta_ext(&self, s: &mut (f64, Vec<u32>), _e: f64, x: &u32) {
        s.1.push(*x);
    }
    fn lambda(&self, _s: &(f64, Vec<u32>)) -> Option<u32> {
        match self {
            Tick::Source(i) => Some(*i),
            Tick::Recorder => None,
        }
    }
    fn ta(&self, s: &(f64, Vec<u32>)) -> f64 {
        s.0
    }
}

fn tie_order(select: Vec<usize>) -> Vec<u32> {
    let mut b = CoupledBuilder::new();
    for i in 0..4 {
        b.add(format!("s{i}"), Tick::Source(i));
    }
    let r = b.add("r", Tick::Recorder);
    for i in 0..4 {
        b.influence(i, r);
    }
    b.select_order(select.clone());
    let model = b
        .build(|_: usize, _: usize, y: &u32| Some(*y))
        .expect("valid");
    // SELECT(E) is the member of E that comes first in the order.
    let first_of_123 = select.iter().copied().find(|i| (1..=3).contains(i));
    assert_eq!(model.select(&[1, 3, 2]), first_of_123);
    assert_eq!(model.select(&[]), None);
    let mut sim = Simulator::new(model);
    sim.run_until(f64::INFINITY, |_| false);
    sim.state(r).1.clone()
}

#[test]
fn simultaneous_events_are_processed_in_select_order() {
    assert_eq!(tie_order(vec![0, 1, 2, 3, 4]), vec![0, 1, 2, 3]);
    assert_eq!(tie_order(vec![3, 1, 4, 0, 2]), vec![3, 1, 0, 2]);
    assert_eq!(tie_order(vec![4, 3, 2, 1, 0]), vec![3, 2, 1, 0]);
}

#[test]
fn the_builder_rejects_what_eq_13_forbids() {
    let mut b = CoupledBuilder::new();
    let a = b.add(
        "a",
        Player {
            hold: 1.0,
            serves: true,
        },
    );
    b.influence(a, a);
    assert_eq!(
        b.build(|_: usize, _: usize, _: &()| Some(())).err(),
        Some(CouplingError::SelfInfluence { index: 0 })
    );

    let mut b = CoupledBuilder::new();
    let a = b.add(
        "a",
        Player {
            hold: 1.0,
            serves: true,
        },
    );
    b.influence(a, 5);
    assert_eq!(
        b.build(|_: usize, _: usize, _: &()| Some(())).err(),
        Some(CouplingError::NoSuchComponent {
            index: 5,
            components: 1
        })
    );

    let mut b = CoupledBuilder::new();
    b.add(
        "a",
        Player {
            hold: 1.0,
            serves: true,
        },
    );
    b.add(
        "b",
        Player {
            hold: 1.0,
            serves: false,
        },
    );
    b.select_order(vec![1, 1]);
    assert_eq!(
        b.build(|_: usize, _: usize, _: &()| Some(())).err(),
        Some(CouplingError::BadSelectOrder)
    );
}

/// Records every transition as bits, to compare runs exactly.
#[derive(Default)]
struct Trace(Vec<(u64, usize, bool)>);

impl Observer<Gpt> for Trace {
    fn internal(&mut self, t: f64, i: usize, _y: Option<&Job>, _s: &GptState) {
        self.0.push((t.to_bits(), i, true));
    }
    fn external(&mut self, t: f64, j: usize, _from: usize, _x: &Job, _s: &GptState) {
        self.0.push((t.to_bits(), j, false));
    }
}

#[test]
fn the_same_model_gives_the_same_transitions_bit_for_bit() {
    let run = || {
        let sim = gpt(0.1, 200, 0.37, ["g", "p", "t"]);
        let (model, states, ()) = sim.into_parts();
        let mut sim = Simulator::with_states(model, states, Trace::default());
        sim.run_until(f64::INFINITY, |_| false);
        let (_, states, trace) = sim.into_parts();
        (trace.0, states)
    };
    let (a, sa) = run();
    let (b, sb) = run();
    assert!(a.len() > 400);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
}

#[test]
fn devstone_transition_counts_match_the_formulas() {
    for kind in [Kind::LI, Kind::HI, Kind::HO] {
        for (w, d) in [(1, 1), (2, 3), (5, 1), (7, 4), (10, 10)] {
            let mut sim = Simulator::new(devstone::build(kind, w, d, 3));
            sim.run_until(f64::INFINITY, |_| false);
            let want = devstone::expected_internals(kind, w, d);
            // The seeder's one internal transition comes on top.
            assert_eq!(sim.internal_transitions(), want + 1, "{kind:?} {w}x{d}");
            assert_eq!(sim.external_transitions(), want, "{kind:?} {w}x{d}");
            let n = sim.model().len();
            assert_eq!(n as u64, devstone::atomics(w, d) + 1);
            let (mut int, mut ext, mut ev) = (0, 0, 0);
            for i in 1..n {
                let s = sim.state(i);
                int += s.internals;
                ext += s.externals;
                ev += s.events;
            }
            assert_eq!((int, ext, ev), (want, want, want), "{kind:?} {w}x{d}");
            assert_eq!(sim.time(), 0.0);
        }
    }
}
