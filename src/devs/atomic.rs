//! The atomic DEVS model (eq. 6-11): the trait every component implements.

/// An atomic DEVS model M = (X, S, Y, δ_int, δ_ext, λ, t_a) (eq. 6).
///
/// `self` holds the model's fixed parameters; the sequential state `S` is kept
/// apart, so that the transition functions are plain functions of
/// (state, elapsed time, input). The transitions apply in place: `delta_int`
/// replaces `*s` by δ_int(s). In place means no allocation per event even for
/// states that own heap memory; a model checker that explores states clones
/// first, or calls [`Atomic::next_int`] / [`Atomic::next_ext`], which do that.
///
/// Preconditions the simulator relies on: `ta` returns a non-negative number
/// or `f64::INFINITY` (passive), never NaN; `delta_ext` is called with
/// `0 <= elapsed <= ta(s)` (the total state set Q, eq. 7).
pub trait Atomic {
    /// X, the external input events.
    type X;
    /// Y, the external output events.
    type Y;
    /// S, the sequential states.
    type S;

    /// The state the model starts a simulation in.
    fn initial_state(&self) -> Self::S;

    /// δ_int: S → S (eq. 8), in place.
    fn delta_int(&self, s: &mut Self::S);

    /// δ_ext: Q × X → S (eq. 9), in place; `elapsed` is e in (s, e) ∈ Q.
    fn delta_ext(&self, s: &mut Self::S, elapsed: f64, x: &Self::X);

    /// λ (eq. 11), called just before δ_int; `None` emits nothing.
    fn lambda(&self, s: &Self::S) -> Option<Self::Y>;

    /// t_a: S → [0, ∞] (eq. 10).
    fn ta(&self, s: &Self::S) -> f64;

    /// δ_int(s) as a value, leaving `s` alone.
    fn next_int(&self, s: &Self::S) -> Self::S
    where
        Self::S: Clone,
    {
        let mut next = s.clone();
        self.delta_int(&mut next);
        next
    }

    /// δ_ext((s, elapsed), x) as a value, leaving `s` alone.
    fn next_ext(&self, s: &Self::S, elapsed: f64, x: &Self::X) -> Self::S
    where
        Self::S: Clone,
    {
        let mut next = s.clone();
        self.delta_ext(&mut next, elapsed, x);
        next
    }
}
