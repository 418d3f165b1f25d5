//! The coupled DEVS model (eq. 12-14): components, influences, output
//! translations and the SELECT tie-breaker, and a builder that checks eq. 13-14.

use super::Atomic;
use std::fmt;

/// The output translations Z_ij: Y_i → X_j (eq. 14) of a coupled model.
///
/// `None` is the null event (the paper's e0, "NOTHING DO"): j makes no
/// transition at all, so its elapsed time runs on. Any `Fn(usize, usize, &Y) ->
/// Option<X>` is a translation.
pub trait Translate<M: Atomic> {
    /// Z_ij(y): what the output `y` of component `from` means to component `to`.
    fn translate(&self, from: usize, to: usize, y: &M::Y) -> Option<M::X>;

    /// Calls `deliver(j, x)` for each j of `influences` (I_from), in their
    /// order, whose Z_from,j(y) = x is not the null event. The default asks
    /// [`Translate::translate`] of every j; a coupling that knows which
    /// influencees an output reaches may go to those directly, in the same
    /// order with the same events.
    #[inline]
    fn route(&self, from: usize, influences: &[u32], y: &M::Y, deliver: impl FnMut(usize, M::X)) {
        route_each(self, from, influences, y, deliver)
    }
}

/// [`Translate::route`]'s default, for a coupling whose own `route` falls
/// back to it: asks `z` of every j of `influences`, in order, and delivers
/// the events that are not null.
#[inline]
pub fn route_each<M: Atomic, Z: Translate<M> + ?Sized>(
    z: &Z,
    from: usize,
    influences: &[u32],
    y: &M::Y,
    mut deliver: impl FnMut(usize, M::X),
) {
    for &j in influences {
        let j = j as usize;
        if let Some(x) = z.translate(from, j, y) {
            deliver(j, x);
        }
    }
}

impl<M: Atomic, F: Fn(usize, usize, &M::Y) -> Option<M::X>> Translate<M> for F {
    #[inline]
    fn translate(&self, from: usize, to: usize, y: &M::Y) -> Option<M::X> {
        self(from, to, y)
    }
}

/// A coupled model DN = (D, {M_i}, {I_i}, {Z_ij}, SELECT) (eq. 12).
///
/// D is `0..len()`; components are all of type `M` (an enum when they are of
/// different kinds), so the simulator calls them without dynamic dispatch.
/// SELECT is given as a priority order: SELECT(E) is the member of E that
/// comes first in it, which is how DEVS-Scheme's priority list defines it.
/// A hierarchical model is simulated as its flattening (the coupled model is
/// closed under coupling): nested SELECTs become the lexicographic order of
/// the components' paths (see [`super::devstone`]).
pub struct Coupled<M: Atomic, Z> {
    names: Vec<String>,
    components: Vec<M>,
    /// I_i of component i is `targets[starts[i]..starts[i + 1]]`.
    starts: Vec<u32>,
    targets: Vec<u32>,
    /// `rank[i]`: i's place in the SELECT order (0 first).
    rank: Vec<u32>,
    translate: Z,
}

impl<M: Atomic, Z: Translate<M>> Coupled<M, Z> {
    /// The number of components |D|.
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// True when D is empty.
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// Component i, M_i.
    pub fn component(&self, i: usize) -> &M {
        &self.components[i]
    }

    /// The name of component i.
    pub fn name(&self, i: usize) -> &str {
        &self.names[i]
    }

    /// The index of the component called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// I_i, the influences of component i (eq. 12-13).
    #[inline]
    pub fn influences(&self, i: usize) -> &[u32] {
        &self.targets[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    /// Z_ij(y) (eq. 14).
    #[inline]
    pub fn translate(&self, from: usize, to: usize, y: &M::Y) -> Option<M::X> {
        self.translate.translate(from, to, y)
    }

    /// Z_ij(y) for every j in I_i, in order, without the null events
    /// ([`Translate::route`]).
    #[inline]
    pub fn route(&self, from: usize, y: &M::Y, deliver: impl FnMut(usize, M::X)) {
        self.translate
            .route(from, self.influences(from), y, deliver)
    }

    /// Component i's place in the SELECT order; lower is selected first.
    #[inline]
    pub fn rank(&self, i: usize) -> u32 {
        self.rank[i]
    }

    /// SELECT(E) (eq. 12): the member of `imminent` that SELECT picks, `None`
    /// for an empty set.
    pub fn select(&self, imminent: &[usize]) -> Option<usize> {
        imminent.iter().copied().min_by_key(|&i| self.rank[i])
    }
}

/// Why a coupled model's structure is not a valid DN (eq. 12-14).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CouplingError {
    /// An influence names a component that does not exist.
    NoSuchComponent { index: usize, components: usize },
    /// i ∈ I_i, which eq. 13 forbids.
    SelfInfluence { index: usize },
    /// The SELECT order is not a permutation of the components.
    BadSelectOrder,
    /// More components or couplings than the kernel's u32 indices hold.
    TooLarge,
}

impl fmt::Display for CouplingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CouplingError::NoSuchComponent { index, components } => {
                write!(
                    f,
                    "component {index} does not exist (there are {components})"
                )
            }
            CouplingError::SelfInfluence { index } => {
                write!(
                    f,
                    "component {index} influences itself (eq. 13: i is not in I_i)"
                )
            }
            CouplingError::BadSelectOrder => {
                write!(f, "the SELECT order must list every component exactly once")
            }
            CouplingError::TooLarge => write!(f, "more than 2^32 - 1 components or couplings"),
        }
    }
}

impl std::error::Error for CouplingError {}

/// Builds a [`Coupled`] model: add components, then influences, then a SELECT
/// order (by default the order the components were added in).
pub struct CoupledBuilder<M: Atomic> {
    names: Vec<String>,
    components: Vec<M>,
    influences: Vec<Vec<usize>>,
    select: Option<Vec<usize>>,
}

impl<M: Atomic> Default for CoupledBuilder<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: Atomic> CoupledBuilder<M> {
    pub fn new() -> Self {
        CoupledBuilder {
            names: Vec::new(),
            components: Vec::new(),
            influences: Vec::new(),
            select: None,
        }
    }

    /// Adds component M_i and returns its index i.
    pub fn add(&mut self, name: impl Into<String>, model: M) -> usize {
        self.names.push(name.into());
        self.components.push(model);
        self.influences.push(Vec::new());
        self.components.len() - 1
    }

    /// Puts `to` in I_from. Adding the same influence twice keeps one
    /// (I_i is a set). Checked in [`CoupledBuilder::build`].
    pub fn influence(&mut self, from: usize, to: usize) -> &mut Self {
        if let Some(set) = self.influences.get_mut(from) {
            if !set.contains(&to) {
                set.push(to);
            }
        } else {
            // Remember the bad index so that build reports it.
            self.influences.resize_with(from + 1, Vec::new);
            self.influences[from].push(to);
        }
        self
    }

    /// Sets SELECT's priority order: `order[0]` is selected first.
    pub fn select_order(&mut self, order: Vec<usize>) -> &mut Self {
        self.select = Some(order);
        self
    }

    /// Checks eq. 13 (I_i ⊂ D, i ∉ I_i) and the SELECT order, and builds the
    /// coupled model with the translations Z.
    pub fn build<Z: Translate<M>>(self, translate: Z) -> Result<Coupled<M, Z>, CouplingError> {
        let n = self.components.len();
        if u32::try_from(n).is_err() {
            return Err(CouplingError::TooLarge);
        }
        if self.influences.len() > n {
            return Err(CouplingError::NoSuchComponent {
                index: self.influences.len() - 1,
                components: n,
            });
        }
        let mut starts = Vec::with_capacity(n + 1);
        let mut targets = Vec::new();
        for (i, set) in self.influences.iter().enumerate() {
            starts.push(u32::try_from(targets.len()).map_err(|_| CouplingError::TooLarge)?);
            for &j in set {
                if j >= n {
                    return Err(CouplingError::NoSuchComponent {
                        index: j,
                        components: n,
                    });
                }
                if j == i {
                    return Err(CouplingError::SelfInfluence { index: i });
                }
                // j < n and n fits in u32 (checked above).
                targets.push(j as u32);
            }
        }
        starts.push(u32::try_from(targets.len()).map_err(|_| CouplingError::TooLarge)?);
        let order = self.select.unwrap_or_else(|| (0..n).collect());
        let mut rank = vec![u32::MAX; n];
        if order.len() != n {
            return Err(CouplingError::BadSelectOrder);
        }
        for (r, &i) in order.iter().enumerate() {
            if i >= n || rank[i] != u32::MAX {
                return Err(CouplingError::BadSelectOrder);
            }
            // r < n, which fits in u32.
            rank[i] = r as u32;
        }
        Ok(Coupled {
            names: self.names,
            components: self.components,
            starts,
            targets,
            rank,
            translate,
        })
    }
}
