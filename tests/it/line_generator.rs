//! The generator (eq. 25-33) in the experimental frame, against delivery
//! times and figures derived by hand, and the frame's accounting identities.

use torpl::devs::Atomic;
use torpl::line::{
    DeviceEvent, DeviceOp, End, LineSpec, Move, MoveMatrix, Report, RobotInput, RobotModel,
    RobotOutput, RobotTimes, StartMode, Stop, generator_deliveries, simulate, simulate_generator,
};

const EPS: f64 = 1e-9;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= EPS * (1.0 + a.abs().max(b.abs()))
}

macro_rules! assert_close {
    ($a:expr, $b:expr) => {{
        let (a, b): (f64, f64) = ($a, $b);
        assert!(close(a, b), "{} = {a}, want {b}", stringify!($a));
    }};
}

/// Pickups and places of 1 s, empty moves 2|i − j| s, holding moves 3 s.
fn simple(tooling: &[f64]) -> (LineSpec, MoveMatrix) {
    let n = tooling.len() + 2;
    let mut t = vec![0.0];
    t.extend_from_slice(tooling);
    t.push(0.0);
    let spec = LineSpec::new(t, vec![1.0; n], vec![1.0; n]);
    let moves = MoveMatrix::from_fn(n, |i, j, holding| {
        if holding {
            3.0
        } else {
            2.0 * i.abs_diff(j) as f64
        }
    })
    .expect("finite times");
    (spec, moves)
}

/// The accounting identities every report satisfies.
fn check_identities(r: &Report) {
    for d in &r.devices {
        assert_close!(d.free + d.ready + d.working, 1.0);
    }
    assert_close!(r.robot.total(), r.sim_time);
    if let Some(f) = r.flow_time {
        assert_close!(f.processing + f.transfer + f.waiting, f.mean);
    }
}

/// One machine M1 between feeder M0 and output M2.
///
/// The robot starts at M0. It picks the first part up (e00 + u0), carries it
/// to M1 (h01 + p1) and, with nothing else eligible (the feeder's part may go
/// on only when M1 is FREE, eq. 24), waits τ1. When M1 is READY it picks the
/// part up (e11 + u1), delivers it (h12 + p2), goes back for the next part
/// (e20 + u0), brings it (h01 + p1), and waits τ1 again. So
///   d1 = e00 + u0 + h01 + p1 + τ1 + e11 + u1 + h12 + p2,
///   C  = e20 + u0 + h01 + p1 + τ1 + e11 + u1 + h12 + p2 = τ1 + R,
/// with R the robot's work per part. With no buffer and a robot that cannot
/// fetch a part while M1 is busy, the cycle is τ1 + R whether the robot is the
/// bottleneck (τ1 < R) or the machine is (τ1 > R), not max(τ1, R): what changes
/// between the two is who waits. Per cycle M1 is WORKING τ1, READY e11 + u1
/// (a device changes at the END of the pickup), FREE the rest; the robot idles
/// τ1 per part. Each part flows u0 + h01 + p1 + τ1 + e11 + u1 + h12 + p2:
/// processing τ1, transfer the pickups, holding moves and places, waiting e11.
fn one_machine(tau: f64) {
    let (e00, e11, e20) = (0.0, 0.0, 4.0);
    let (u0, u1, p1, p2, h01, h12) = (1.0, 0.5, 1.5, 0.75, 3.0, 2.5);
    let spec = LineSpec::new(vec![0.0, tau, 0.0], vec![u0, u1, 0.0], vec![0.0, p1, p2]);
    let empty = vec![e00, 9.0, 9.0, 9.0, e11, 9.0, e20, 9.0, 9.0];
    let holding = vec![9.0, h01, 9.0, 9.0, 9.0, h12, 9.0, 9.0, 9.0];
    let moves = MoveMatrix::new(3, empty, holding).expect("finite times");
    let n = 10u64;
    let (r, times) = generator_deliveries(&spec, &moves, Stop::Parts(n)).expect("valid line");

    let robot_work = e20 + u0 + h01 + p1 + e11 + u1 + h12 + p2;
    let cycle = tau + robot_work;
    let d1 = e00 + u0 + h01 + p1 + tau + e11 + u1 + h12 + p2;
    assert_eq!(times.len(), n as usize);
    for (k, &t) in times.iter().enumerate() {
        assert_close!(t, d1 + k as f64 * cycle);
    }
    let nf = n as f64;
    let sim = d1 + (nf - 1.0) * cycle;
    assert_eq!(r.end, End::Parts);
    assert_eq!(r.details_completed, n);
    assert_close!(r.sim_time, sim);
    assert_close!(r.cycle_time.expect("10 deliveries"), cycle);
    assert_close!(
        r.throughput_per_hour.expect("10 deliveries"),
        3600.0 / cycle
    );

    let m1 = r.devices[1];
    assert_close!(m1.working, nf * tau / sim);
    assert_close!(m1.ready, nf * (e11 + u1) / sim);
    assert_close!(r.devices[0].ready, 1.0);
    assert_close!(r.devices[2].free, 1.0);

    let want = RobotTimes {
        move_empty: e00 + (nf - 1.0) * e20 + nf * e11,
        move_holding: nf * (h01 + h12),
        pickup: nf * (u0 + u1),
        place: nf * (p1 + p2),
        idle: nf * tau,
    };
    assert_close!(r.robot.move_empty, want.move_empty);
    assert_close!(r.robot.move_holding, want.move_holding);
    assert_close!(r.robot.pickup, want.pickup);
    assert_close!(r.robot.place, want.place);
    assert_close!(r.robot.idle, want.idle);

    let f = r.flow_time.expect("parts were delivered");
    assert_close!(f.processing, tau);
    assert_close!(f.transfer, u0 + h01 + p1 + u1 + h12 + p2);
    assert_close!(f.waiting, e11);
    assert_close!(f.mean, u0 + h01 + p1 + tau + e11 + u1 + h12 + p2);

    // Moves: 0→1 and 1→2 holding n times each, 2→0 empty n − 1 times; the
    // zero-length empty moves 0→0 and 1→1 are not moves.
    let moves: Vec<(usize, usize, bool, u64)> = r
        .moves
        .iter()
        .map(|m| (m.from, m.to, m.holding, m.count))
        .collect();
    assert_eq!(
        moves,
        vec![(0, 1, true, n), (1, 2, true, n), (2, 0, false, n - 1)]
    );
    check_identities(&r);
}

#[test]
fn one_machine_robot_bound_cycle_is_tau_plus_the_robot_work() {
    // τ1 = 2 < R = 13.25: C = 15.25.
    one_machine(2.0);
}

#[test]
fn one_machine_machine_bound_cycle_is_tau_plus_the_robot_work() {
    // τ1 = 40 > R = 13.25: C = 53.25.
    one_machine(40.0);
}

/// Two machines, τ1 = 10, τ2 = 4; pickups and places 1 s, empty moves
/// 2|i − j| s, holding moves 3 s. Fetch(i) from k takes 2|k − i| + 1 s, a
/// delivery i → i+1 takes 4 s. By hand (k is the robot's device):
///   0: s_a = {0}, fetch 0 -> 1; deliver -> 5, M1 works until 15; k = 1, s_a = ∅.
///  15: M1 READY; s_a = {1}: fetch 1 -> 16; deliver -> 20, M2 until 24; k = 2.
///  20: s_a = {0}: fetch 0 (4 + 1) -> 25; deliver -> 29, M1 until 39; k = 1.
///  29: s_a = {2} (M2 READY since 24): fetch 2 -> 32; deliver -> 36 (part 1); k = 3.
///  36: s_a = ∅ (M1 works).  39: s_a = {1}: fetch 1 (4 + 1) -> 44; deliver -> 48,
///      M2 until 52; k = 2.  48: s_a = {0}: fetch 0 -> 53; deliver -> 57, M1 until
///      67; k = 1.  57: s_a = {2}: fetch 2 -> 60; deliver -> 64 (part 2); k = 3.
///  67: the state of 39 again, so deliveries come every 28 s: 36, 64, 92, 120, ...
/// Part 1 flows 0..36: processing 14, transfer 3 × 5 = 15, waiting 24..31 at M2 = 7.
/// Part 2 flows 24..64 = 40: processing 14, transfer 15, waiting 39..43 at M1 and
/// 52..59 at M2 = 11; later parts like part 2.
#[test]
fn two_machines_deliver_at_the_hand_computed_times() {
    let (spec, moves) = simple(&[10.0, 4.0]);
    let (r, times) = generator_deliveries(&spec, &moves, Stop::Parts(6)).expect("valid line");
    assert_eq!(times, vec![36.0, 64.0, 92.0, 120.0, 148.0, 176.0]);
    assert_eq!(r.sim_time, 176.0);
    // Deliveries 3..6: (176 − 92) / 3.
    assert_close!(r.cycle_time.expect("6 deliveries"), 28.0);
    let f = r.flow_time.expect("parts were delivered");
    assert_close!(f.mean, (36.0 + 5.0 * 40.0) / 6.0);
    assert_close!(f.processing, 14.0);
    assert_close!(f.transfer, 15.0);
    assert_close!(f.waiting, (7.0 + 5.0 * 11.0) / 6.0);
    check_identities(&r);
}

/// Three machines, τ = 8, 3, 5, the same robot times. By hand:
///   0: fetch 0 -> 1, deliver -> 5 (M1 until 13); k = 1; idle.
///  13: fetch 1 -> 14, deliver -> 18 (M2 until 21); k = 2; s_a = {0}.
///  18: fetch 0 (5) -> 23, deliver -> 27 (M1 until 35); k = 1; s_a = {2}.
///  27: fetch 2 (3) -> 30, deliver -> 34 (M3 until 39); k = 3; idle.
///  35: s_a = {1}: fetch 1 (5) -> 40, deliver -> 44 (M2 until 47); k = 2;
///      s_a = {0, 3} (M3 READY since 39): 3 is nearer.
///  44: fetch 3 (3) -> 47, deliver -> 51 (part 1); k = 4; s_a = {0, 2}: 2 nearer.
///  51: fetch 2 (5) -> 56, deliver -> 60 (M3 until 65); k = 3; s_a = {0}.
///  60: fetch 0 (7) -> 67, deliver -> 71 (M1 until 79); k = 1; s_a = {3}.
///  71: fetch 3 (5) -> 76, deliver -> 80 (part 2); k = 4; s_a = {1}.
///  80: fetch 1 (7) -> 87, deliver -> 91 (M2 until 94); k = 2; s_a = {0}.
///  91: fetch 0 (5) -> 96, deliver -> 100 (M1 until 108); k = 1; s_a = {2}.
/// 100: fetch 2 (3) -> 103, deliver -> 107 (M3 until 112); k = 3; idle.
/// 108: s_a = {1}: fetch 1 (5) -> 113, deliver -> 117 (M2 until 120); k = 2;
///      s_a = {0, 3}: 3. 117: fetch 3 -> 120, deliver -> 124 (part 3); k = 4, with
///      M1 FREE, M2 READY, M3 FREE: the state of 51. Period 73, two parts each:
///      51, 80, 124, 153, 197, 226, 270.
#[test]
fn three_machines_deliver_at_the_hand_computed_times_taking_the_nearest_device() {
    let (spec, moves) = simple(&[8.0, 3.0, 5.0]);
    let (r, times) = generator_deliveries(&spec, &moves, Stop::Parts(7)).expect("valid line");
    assert_eq!(times, vec![51.0, 80.0, 124.0, 153.0, 197.0, 226.0, 270.0]);
    // Deliveries 3..7: (270 − 124) / 4.
    assert_close!(r.cycle_time.expect("7 deliveries"), 36.5);
    check_identities(&r);
}

/// As the three-machine line, but τ3 = 10: M3 (working since 34) completes at
/// 44, exactly when the robot ends its PLACE on M2 and decides. Device
/// completions come first, so s_a = {0, 3} and the robot takes 3 (distance 1):
/// fetch 3 -> 47, deliver -> 51. Deciding before M3's completion would see
/// s_a = {0} and fetch the feeder's part instead.
#[test]
fn a_completion_at_the_decision_instant_is_seen_by_the_decision() {
    let (spec, moves) = simple(&[8.0, 3.0, 10.0]);
    let (_, times) = generator_deliveries(&spec, &moves, Stop::Parts(1)).expect("valid line");
    assert_eq!(times, vec![51.0]);
}

#[test]
fn machines_with_a_start_signal_are_started_at_once_and_deliver_the_same() {
    let (mut spec, moves) = simple(&[8.0, 3.0, 5.0]);
    let (plain, times) = generator_deliveries(&spec, &moves, Stop::Parts(7)).expect("valid line");
    spec.start = vec![StartMode::Signal; 5];
    let (signal, signal_times) =
        generator_deliveries(&spec, &moves, Stop::Parts(7)).expect("valid line");
    assert_eq!(signal_times, times);
    assert_eq!(signal.devices, plain.devices);
    assert_eq!(signal.flow_time, plain.flow_time);
    // One more event, the START, per PLACE on a machine (parts still on the
    // line at the end included).
    let places_on_machines: u64 = plain
        .moves
        .iter()
        .filter(|m| m.holding && (1..=3).contains(&m.to))
        .map(|m| m.count)
        .sum();
    assert!(places_on_machines >= 21);
    assert_eq!(signal.events, plain.events + places_on_machines);
}

#[test]
fn a_horizon_cuts_the_run_and_accounts_for_the_operation_under_way() {
    let (spec, moves) = simple(&[10.0, 4.0]);
    // At 30.5 the robot is 1.5 s into fetching from M2 (started at 29): its
    // 2 s move is under way. Deliveries so far: none (the first is at 36).
    let r = simulate_generator(&spec, &moves, Stop::Horizon(30.5)).expect("valid line");
    assert_eq!(r.end, End::Horizon);
    assert_eq!(r.sim_time, 30.5);
    assert_eq!(r.details_completed, 0);
    assert_eq!(r.flow_time, None);
    assert_eq!(r.cycle_time, None);
    // Robot: empty moves 0 + 0 + 4 + 1.5, holding 3 × 3, pickups 3, places 3,
    // idle 5..15 = 10.
    assert_close!(r.robot.move_empty, 5.5);
    assert_close!(r.robot.move_holding, 9.0);
    assert_close!(r.robot.pickup, 3.0);
    assert_close!(r.robot.place, 3.0);
    assert_close!(r.robot.idle, 10.0);
    // M1: free 0..5, working 5..15, ready 15..16, free 16..29, working 29..30.5.
    let m1 = r.devices[1];
    assert_close!(m1.free * 30.5, 18.0);
    assert_close!(m1.working * 30.5, 11.5);
    assert_close!(m1.ready * 30.5, 1.0);
    check_identities(&r);

    // Over a long horizon the cycle time is the steady one.
    let r = simulate_generator(&spec, &moves, Stop::Horizon(10_000.0)).expect("valid line");
    assert_close!(r.cycle_time.expect("many deliveries"), 28.0);
    check_identities(&r);
}

#[test]
fn bad_lines_are_errors_not_panics() {
    let (spec, _) = simple(&[1.0]);
    let bad = MoveMatrix::new(3, vec![0.0; 9], vec![f64::NAN; 9]);
    assert!(bad.is_err());
    let mut s = spec.clone();
    s.tooling[1] = -1.0;
    let moves = MoveMatrix::from_fn(3, |_, _, _| 1.0).expect("finite times");
    assert!(simulate_generator(&s, &moves, Stop::Parts(1)).is_err());
    let mut s = spec.clone();
    s.place.pop();
    assert!(simulate_generator(&s, &moves, Stop::Parts(1)).is_err());
    let s = LineSpec::new(vec![0.0], vec![0.0], vec![0.0]);
    assert!(simulate_generator(&s, &moves, Stop::Parts(1)).is_err());
    // A move-time source without the pair the generator needs.
    let small = MoveMatrix::from_fn(2, |_, _, _| 1.0).expect("finite times");
    assert!(simulate_generator(&spec, &small, Stop::Parts(1)).is_err());
}

/// A robot that plays a fixed script of operations, one per time advance:
/// another robot model in the generator's place.
struct Script(Vec<RobotOutput>);

impl Atomic for Script {
    type X = RobotInput;
    type Y = RobotOutput;
    /// The next step and the time left in it.
    type S = (usize, f64);

    fn initial_state(&self) -> (usize, f64) {
        (0, self.duration(0))
    }
    fn delta_int(&self, s: &mut (usize, f64)) {
        *s = (s.0 + 1, self.duration(s.0 + 1));
    }
    fn delta_ext(&self, s: &mut (usize, f64), e: f64, _x: &RobotInput) {
        // A completion does not change the script: keep the step's end.
        s.1 -= e;
    }
    fn lambda(&self, s: &(usize, f64)) -> Option<RobotOutput> {
        self.0.get(s.0).copied()
    }
    fn ta(&self, s: &(usize, f64)) -> f64 {
        s.1
    }
}

impl Script {
    fn duration(&self, step: usize) -> f64 {
        self.0
            .get(step)
            .map_or(f64::INFINITY, RobotOutput::duration)
    }
}

impl RobotModel for Script {
    fn unreported(&self, _s: &(usize, f64), _elapsed: f64) -> RobotTimes {
        RobotTimes::default()
    }
}

fn step(
    from: usize,
    to: usize,
    holding: bool,
    mv: f64,
    event: DeviceEvent,
    device: usize,
    op: f64,
) -> RobotOutput {
    let moved = (mv > 0.0).then_some(Move {
        from,
        to,
        holding,
        duration: mv,
    });
    RobotOutput {
        moved,
        op: Some(DeviceOp {
            event,
            device,
            duration: op,
        }),
    }
}

#[test]
fn another_robot_model_can_take_the_generators_place() {
    // The generator's first part on the two-machine line, as a script.
    let (spec, _) = simple(&[10.0, 4.0]);
    let script = Script(vec![
        step(0, 0, false, 0.0, DeviceEvent::Pickup, 0, 1.0),
        step(0, 1, true, 3.0, DeviceEvent::Place, 1, 1.0),
        // Waits for M1 (5..15) with a long empty move to nowhere new.
        step(1, 1, false, 10.0, DeviceEvent::Pickup, 1, 1.0),
        step(1, 2, true, 3.0, DeviceEvent::Place, 2, 1.0),
        step(2, 2, false, 4.0, DeviceEvent::Pickup, 2, 1.0),
        step(2, 3, true, 3.0, DeviceEvent::Place, 3, 1.0),
    ]);
    let (r, ()) = simulate(&spec, script, Stop::Parts(1), ()).expect("valid line");
    assert_eq!(r.end, End::Parts);
    assert_eq!(r.sim_time, 29.0);
    let f = r.flow_time.expect("one part");
    assert_close!(f.mean, 29.0);
    assert_close!(f.processing, 14.0);
    assert_close!(f.transfer, 15.0);
    assert_close!(f.waiting, 0.0);
    check_identities(&r);
}

#[test]
fn an_illegal_operation_fails_the_device_and_ends_the_run() {
    let (spec, _) = simple(&[10.0, 4.0]);
    let script = Script(vec![
        step(0, 0, false, 0.0, DeviceEvent::Pickup, 0, 1.0),
        step(0, 1, true, 3.0, DeviceEvent::Place, 1, 1.0),
        // M1 is WORKING until 15: picking its part up at 7 is a Failure.
        step(1, 1, false, 1.0, DeviceEvent::Pickup, 1, 1.0),
        step(1, 2, true, 3.0, DeviceEvent::Place, 2, 1.0),
    ]);
    let (r, ()) = simulate(&spec, script, Stop::Parts(1), ()).expect("valid line");
    assert_eq!(r.end, End::Failure);
    assert_eq!(r.sim_time, 7.0);
    let f = r.failure.clone().expect("a failure");
    assert_eq!((f.device, f.event, f.time), (1, DeviceEvent::Pickup, 7.0));
    assert_eq!(f.message, "PICKUP from a machine in state WORKING");
    check_identities(&r);
}

#[test]
fn a_robot_that_stops_acting_ends_the_run_as_stalled() {
    let (spec, _) = simple(&[10.0, 4.0]);
    let script = Script(vec![step(0, 0, false, 0.0, DeviceEvent::Pickup, 0, 1.0)]);
    let (r, ()) = simulate(&spec, script, Stop::Parts(3), ()).expect("valid line");
    assert_eq!(r.end, End::Stalled);
    assert_eq!(r.details_completed, 0);
    assert_eq!(r.sim_time, 1.0);
    check_identities(&r);
}
