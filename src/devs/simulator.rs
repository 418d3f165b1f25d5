//! The abstract simulator of a coupled model (eq. 12): a coordinator over an
//! indexed event queue, classic-DEVS semantics with SELECT, and observers.

use super::queue::{EventQueue, key, key_time};
use super::{Atomic, Coupled, Translate};

/// Sees every transition the simulator makes, for traces. `()` sees nothing
/// and compiles away.
pub trait Observer<M: Atomic> {
    /// Component `i` made its internal transition at time `t`, after emitting
    /// `y` (λ of its old state); `s` is its new state.
    #[inline]
    fn internal(&mut self, t: f64, i: usize, y: Option<&M::Y>, s: &M::S) {
        let _ = (t, i, y, s);
    }

    /// Component `j` made an external transition at time `t` on input `x`
    /// from component `from`; `s` is its new state.
    #[inline]
    fn external(&mut self, t: f64, j: usize, from: usize, x: &M::X, s: &M::S) {
        let _ = (t, j, from, x, s);
    }
}

impl<M: Atomic> Observer<M> for () {}

/// An observer that may be absent.
impl<M: Atomic, O: Observer<M>> Observer<M> for Option<O> {
    #[inline]
    fn internal(&mut self, t: f64, i: usize, y: Option<&M::Y>, s: &M::S) {
        if let Some(o) = self {
            o.internal(t, i, y, s);
        }
    }

    #[inline]
    fn external(&mut self, t: f64, j: usize, from: usize, x: &M::X, s: &M::S) {
        if let Some(o) = self {
            o.external(t, j, from, x, s);
        }
    }
}

/// Two observers, each told everything, the first first.
impl<M: Atomic, A: Observer<M>, B: Observer<M>> Observer<M> for (A, B) {
    #[inline]
    fn internal(&mut self, t: f64, i: usize, y: Option<&M::Y>, s: &M::S) {
        self.0.internal(t, i, y, s);
        self.1.internal(t, i, y, s);
    }

    #[inline]
    fn external(&mut self, t: f64, j: usize, from: usize, x: &M::X, s: &M::S) {
        self.0.external(t, j, from, x, s);
        self.1.external(t, j, from, x, s);
    }
}

impl<M: Atomic, O: Observer<M>> Observer<M> for &mut O {
    #[inline]
    fn internal(&mut self, t: f64, i: usize, y: Option<&M::Y>, s: &M::S) {
        (**self).internal(t, i, y, s);
    }

    #[inline]
    fn external(&mut self, t: f64, j: usize, from: usize, x: &M::X, s: &M::S) {
        (**self).external(t, j, from, x, s);
    }
}

/// Simulates a [`Coupled`] model.
///
/// One step: i* = SELECT of the components whose next-event time t_n is least
/// (the top of the queue); the clock jumps to t_n(i*); y = λ_{i*}(s_{i*});
/// i* makes its internal transition; for each j in I_{i*} with
/// Z_{i*,j}(y) = x ≠ null, j makes its external transition δ_ext((s_j, t − t_l(j)), x);
/// each component that moved is rescheduled at t + t_a. The same model and
/// initial states give the same sequence of transitions, bit for bit.
pub struct Simulator<M: Atomic, Z, O = ()> {
    model: Coupled<M, Z>,
    states: Vec<M::S>,
    /// t_l: the time of each component's last transition.
    last: Vec<f64>,
    queue: EventQueue,
    time: f64,
    internal: u64,
    external: u64,
    observer: O,
}

impl<M: Atomic, Z: Translate<M>> Simulator<M, Z, ()> {
    /// A simulator at time 0 with every component in its initial state.
    pub fn new(model: Coupled<M, Z>) -> Self {
        let states = (0..model.len())
            .map(|i| model.component(i).initial_state())
            .collect();
        Self::with_states(model, states, ())
    }
}

impl<M: Atomic, Z: Translate<M>, O: Observer<M>> Simulator<M, Z, O> {
    /// A simulator at time 0 from the given states (one per component, each
    /// with elapsed time 0), reporting to `observer`.
    ///
    /// # Panics
    /// If `states` does not have one state per component.
    pub fn with_states(model: Coupled<M, Z>, states: Vec<M::S>, observer: O) -> Self {
        assert_eq!(states.len(), model.len(), "one state per component");
        let keys = (0..model.len())
            .map(|i| key(model.component(i).ta(&states[i]), model.rank(i)))
            .collect();
        Simulator {
            last: vec![0.0; model.len()],
            queue: EventQueue::new(keys),
            model,
            states,
            time: 0.0,
            internal: 0,
            external: 0,
            observer,
        }
    }

    /// The coupled model.
    pub fn model(&self) -> &Coupled<M, Z> {
        &self.model
    }

    /// Component i's current sequential state.
    pub fn state(&self, i: usize) -> &M::S {
        &self.states[i]
    }

    /// The time of component i's last transition, t_l.
    pub fn last_time(&self, i: usize) -> f64 {
        self.last[i]
    }

    /// The clock: the time of the last event processed.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The time of the next event; ∞ when every component is passive.
    pub fn next_time(&self) -> f64 {
        self.queue.top().map_or(f64::INFINITY, |(_, k)| key_time(k))
    }

    /// Internal transitions made so far (one per event).
    pub fn internal_transitions(&self) -> u64 {
        self.internal
    }

    /// External transitions made so far.
    pub fn external_transitions(&self) -> u64 {
        self.external
    }

    /// The observer.
    pub fn observer(&self) -> &O {
        &self.observer
    }

    /// Gives back the model, the states and the observer.
    pub fn into_parts(self) -> (Coupled<M, Z>, Vec<M::S>, O) {
        (self.model, self.states, self.observer)
    }

    /// Processes one event; returns its time, or `None` when every component
    /// is passive.
    #[inline]
    pub fn step(&mut self) -> Option<f64> {
        let (i, k) = self.queue.top()?;
        let t = key_time(k);
        // ∞ is passive; so is a NaN time advance, which breaks the contract.
        if t.is_nan() || t == f64::INFINITY {
            return None;
        }
        self.time = t;
        let model = &self.model;
        let y = model.component(i).lambda(&self.states[i]);
        {
            let c = model.component(i);
            let s = &mut self.states[i];
            c.delta_int(s);
            self.last[i] = t;
            self.queue.update(i, key(t + c.ta(s), model.rank(i)));
            self.internal += 1;
            self.observer.internal(t, i, y.as_ref(), s);
        }
        if let Some(y) = &y {
            let (states, last, queue) = (&mut self.states, &mut self.last, &mut self.queue);
            let (external, observer) = (&mut self.external, &mut self.observer);
            model.route(i, y, |j, x| {
                let c = model.component(j);
                let s = &mut states[j];
                c.delta_ext(s, t - last[j], &x);
                last[j] = t;
                queue.update(j, key(t + c.ta(s), model.rank(j)));
                *external += 1;
                observer.external(t, j, i, &x, s);
            });
        }
        Some(t)
    }

    /// Processes events while the next one is at or before `until` and
    /// `halt(self)`, asked after each event, is false. Returns the number of
    /// events processed.
    pub fn run_until(&mut self, until: f64, mut halt: impl FnMut(&Self) -> bool) -> u64 {
        let start = self.internal;
        while self.next_time() <= until {
            if self.step().is_none() || halt(self) {
                break;
            }
        }
        self.internal - start
    }
}
