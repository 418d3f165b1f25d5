//! The device transition tables of the paper (eq. 17-21), checked for every
//! kind × state × event, and the device's DEVS model on its own.

use torpl::devs::Atomic;
use torpl::line::device::{DeviceModelState, initial_state};
use torpl::line::{
    DeviceEvent, DeviceKind, DeviceModel, DeviceOutput, DevicePhase, DeviceState, Failure,
    StartMode, device_ext, device_int, device_pickup, device_place, device_start, device_ta,
};

use DeviceEvent::{Pickup, Place, Start};
use DeviceState::{Free, Loaded, Ready, Working};

const KINDS: [DeviceKind; 4] = [
    DeviceKind::Feeder,
    DeviceKind::Machine(StartMode::Place),
    DeviceKind::Machine(StartMode::Signal),
    DeviceKind::Output,
];

/// The only (kind, state, event) that do not fail, and what they lead to.
/// Everything else with PLACE or PICKUP is the paper's Failure; START and e0
/// change nothing except where listed.
fn table() -> Vec<(DeviceKind, DeviceState, DeviceEvent, DeviceState)> {
    let m = DeviceKind::Machine(StartMode::Place);
    let ms = DeviceKind::Machine(StartMode::Signal);
    vec![
        // eq. 18: δ_ext((A, t), e1_i) = C; δ_ext((B, t), e2_i) = A.
        (m, Free, Place, Working),
        (m, Ready, Pickup, Free),
        // START under the paper's start mode: nothing changes.
        (m, Free, Start, Free),
        (m, Ready, Start, Ready),
        (m, Working, Start, Working),
        (m, Loaded, Start, Loaded),
        // With a start signal: PLACE loads, START begins tooling.
        (ms, Free, Place, Loaded),
        (ms, Ready, Pickup, Free),
        (ms, Loaded, Start, Working),
        (ms, Free, Start, Free),
        (ms, Ready, Start, Ready),
        (ms, Working, Start, Working),
        // eq. 19: δ_ext((B, t), e2_0) = B.
        (DeviceKind::Feeder, Ready, Pickup, Ready),
        // eq. 20: δ_ext((A, t), e1_F) = A.
        (DeviceKind::Output, Free, Place, Free),
    ]
}

#[test]
fn every_kind_state_and_event_gives_the_table_entry_or_failure() {
    let table = table();
    let mut checked = 0;
    for kind in KINDS {
        for s in DeviceState::ALL {
            for x in DeviceEvent::ALL {
                let listed = table
                    .iter()
                    .find(|(k, st, ev, _)| *k == kind && *st == s && *ev == x)
                    .map(|e| e.3);
                let got = device_ext(kind, s, Some(x));
                let want = match (listed, x) {
                    (Some(next), _) => Ok(next),
                    // START that is not listed: feeder and output ignore it.
                    (None, Start) => Ok(s),
                    (None, _) => Err(Failure {
                        kind,
                        event: x,
                        state: s,
                    }),
                };
                assert_eq!(got, want, "{kind:?} in {s:?} on {x:?}");
                // device_ext dispatches to the named functions.
                let direct = match x {
                    Place => device_place(kind, s),
                    Pickup => device_pickup(kind, s),
                    Start => Ok(device_start(kind, s)),
                };
                assert_eq!(direct, got);
                checked += 1;
            }
            // eq. 18: δ_ext((s, t), e0) = s.
            assert_eq!(device_ext(kind, s, None), Ok(s));
        }
    }
    assert_eq!(checked, 4 * 4 * 3);
    // The table's entries are all reachable by the loop above: 14 successes.
    assert_eq!(table.len(), 14);
}

#[test]
fn internal_transitions_and_time_advance_follow_eq_17_and_21() {
    // eq. 17: δ_int(A) = A, δ_int(B) = B, δ_int(C) = B; the hidden state stays.
    assert_eq!(device_int(Free), Free);
    assert_eq!(device_int(Ready), Ready);
    assert_eq!(device_int(Working), Ready);
    assert_eq!(device_int(Loaded), Loaded);
    // eq. 21: ∞ in A and B, τ_i in C.
    assert_eq!(device_ta(Free, 7.5), f64::INFINITY);
    assert_eq!(device_ta(Ready, 7.5), f64::INFINITY);
    assert_eq!(device_ta(Working, 7.5), 7.5);
    assert_eq!(device_ta(Loaded, 7.5), f64::INFINITY);
    // S_0 = {B}, S_F = {A}; machines start FREE.
    assert_eq!(initial_state(DeviceKind::Feeder), Ready);
    assert_eq!(initial_state(DeviceKind::Output), Free);
    assert_eq!(initial_state(DeviceKind::Machine(StartMode::Signal)), Free);
    // A loaded device's sensor shows READY.
    assert_eq!(Loaded.sensed(), Ready);
    assert_eq!(Loaded.torpl_name(), "READY");
    assert_eq!(Working.sensed(), Working);
}

#[test]
fn the_device_model_tools_for_tau_and_reports_completion() {
    let m = DeviceModel {
        kind: DeviceKind::Machine(StartMode::Place),
        tooling: 5.0,
        latency: [0.0, 0.0],
        varies: None,
    };
    let s0 = m.initial_state();
    assert_eq!(m.ta(&s0), f64::INFINITY);
    let s1 = m.next_ext(&s0, 3.0, &Place);
    assert_eq!(s1.phase, DevicePhase::Up(Working));
    assert_eq!(m.ta(&s1), 5.0);
    // A START 2 s into the tooling changes nothing, the end stays 3 s away.
    let s2 = m.next_ext(&s1, 2.0, &Start);
    assert_eq!(s2.phase, DevicePhase::Up(Working));
    assert_eq!(m.ta(&s2), 3.0);
    assert_eq!(m.lambda(&s2), Some(DeviceOutput::Ready));
    let s3 = m.next_int(&s2);
    assert_eq!(
        s3,
        DeviceModelState {
            phase: DevicePhase::Up(Ready),
            sigma: f64::INFINITY,
            rng: None,
        }
    );
    assert_eq!(m.lambda(&s3), None);
}

/// A variable tooling time: each part entering C draws its own τ from the
/// device's stream, inside the distribution's support; the states are the
/// deterministic ones.
#[test]
fn a_variable_device_draws_a_tooling_time_per_part() {
    use torpl::cell::Dist;
    use torpl::line::Sampler;
    let sampler = Sampler::new(&Dist::Uniform {
        min: 10.0,
        max: 20.0,
    })
    .expect("a valid distribution");
    let m = DeviceModel {
        kind: DeviceKind::Machine(StartMode::Place),
        tooling: 15.0,
        latency: [0.0, 0.0],
        varies: Some(Box::new(torpl::line::device::Varies {
            tooling: Some(sampler),
            failures: None,
            start_latency: None,
            signal_latency: None,
            stream: torpl::line::sample::stream(3, 0, 1),
        })),
    };
    let mut s = m.initial_state();
    let mut taus = Vec::new();
    for _ in 0..5 {
        s = m.next_ext(&s, 0.0, &Place);
        assert_eq!(s.phase, DevicePhase::Up(Working));
        taus.push(m.ta(&s));
        s = m.next_int(&s);
        assert_eq!(s.phase, DevicePhase::Up(Ready));
        assert_eq!(m.ta(&s), f64::INFINITY);
        s = m.next_ext(&s, 0.0, &Pickup);
    }
    assert!(taus.iter().all(|t| (10.0..=20.0).contains(t)), "{taus:?}");
    assert!(taus.windows(2).any(|w| w[0] != w[1]), "{taus:?}");
    // The same stream draws the same times.
    let mut again = m.initial_state();
    again = m.next_ext(&again, 0.0, &Place);
    assert_eq!(m.ta(&again), taus[0]);
}

#[test]
fn a_failure_is_reported_after_zero_seconds_then_the_device_stays_failed() {
    let m = DeviceModel {
        kind: DeviceKind::Machine(StartMode::Place),
        tooling: 5.0,
        latency: [0.0, 0.0],
        varies: None,
    };
    let working = m.next_ext(&m.initial_state(), 0.0, &Place);
    let failing = m.next_ext(&working, 1.0, &Place);
    let f = Failure {
        kind: m.kind,
        event: Place,
        state: Working,
    };
    assert_eq!(failing.phase, DevicePhase::Failing(f));
    assert_eq!(m.ta(&failing), 0.0);
    assert_eq!(m.lambda(&failing), Some(DeviceOutput::Failure(f)));
    let failed = m.next_int(&failing);
    assert_eq!(failed.phase, DevicePhase::Failed(f));
    assert_eq!(m.ta(&failed), f64::INFINITY);
    assert_eq!(m.lambda(&failed), None);
    assert_eq!(f.to_string(), "PLACE on a machine in state WORKING");
}
