//! Lower bounds on a line's cycle time per resource (after Sethi et al.
//! 1992): the robot's least unload/reload window of a machine, shared by the
//! 1-unit-cycle model of `torpl synth` (its lower bound) and the report's
//! bottleneck.
//!
//! Activity A_i (i = 0..N) takes the part off M_i and puts it on M_{i+1};
//! its work is τ_u(i) + τ_m(i, i+1) holding + τ_p(i+1).

/// The least time machine M_i (1 ≤ i ≤ N) stands between the end of one
/// tooling and the start of the next: A_i's work (unload it, carry the part
/// on), at least either the empty move from M_{i+1} to M_{i−1} or another
/// activity's work, and A_{i−1}'s work (fetch and place the next part).
/// `work[a]` is A_a's work, `empty(a, b)` the empty move's time. A move the
/// line does not know (an infinite time) is left out, so that the window
/// stays a lower bound.
pub fn reload_window(work: &[f64], empty: impl Fn(usize, usize) -> f64, i: usize) -> f64 {
    let other = (0..work.len())
        .filter(|&j| j != i && j != i - 1)
        .map(|j| work[j])
        .fold(f64::INFINITY, f64::min);
    let gap = empty(i + 1, i - 1).min(other);
    work[i] + if gap.is_finite() { gap } else { 0.0 } + work[i - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_takes_the_cheaper_of_the_move_back_and_another_activity() {
        // Two machines: A_0 1 s, A_1 2 s, A_2 3 s.
        let work = [1.0, 2.0, 3.0];
        // M_1: A_1 + min(e(2, 0) = 10, A_2 = 3) + A_0.
        assert_eq!(reload_window(&work, |_, _| 10.0, 1), 2.0 + 3.0 + 1.0);
        // M_2: A_2 + min(e(3, 1) = 0.5, A_0 = 1) + A_1.
        assert_eq!(reload_window(&work, |_, _| 0.5, 2), 3.0 + 0.5 + 2.0);
        // One machine and an unknown move back: A_1 + A_0.
        assert_eq!(reload_window(&work[..2], |_, _| f64::INFINITY, 1), 3.0);
    }
}
