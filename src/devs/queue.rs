//! The simulator's event queue over components keyed by (next-event time,
//! SELECT rank), so that the top is SELECT(imminent): for a model of a few
//! components a scan ([`ScanQueue`]), else an indexed binary min-heap
//! ([`IndexedHeap`]).

/// The heap key of a component: its next-event time t_n in the high 64 bits,
/// its SELECT rank in the low 32. For t_n ≥ 0 (including +∞) the IEEE-754 bit
/// pattern orders like the number, so one integer comparison orders by time
/// and then by SELECT, deterministically.
#[inline]
pub(crate) fn key(tn: f64, rank: u32) -> u128 {
    // `+ 0.0` turns -0.0 into +0.0, whose bit pattern sorts first.
    (u128::from((tn + 0.0).to_bits()) << 32) | u128::from(rank)
}

/// The time part of a key.
#[inline]
pub(crate) fn key_time(k: u128) -> f64 {
    // The high 64 bits are exactly the f64 bit pattern stored by `key`.
    f64::from_bits((k >> 32) as u64)
}

/// The most items [`EventQueue`] keeps in a [`ScanQueue`]: below this a
/// scan of the keys costs less than a heap's sifting (the robot line of 10
/// devices has 13 components).
pub(crate) const SCAN_LIMIT: usize = 32;

/// The items `0..n` with their keys, the least on top: a [`ScanQueue`] for
/// at most [`SCAN_LIMIT`] items, else an [`IndexedHeap`]. Keys are distinct
/// (each holds its item's SELECT rank), so both give the same top.
pub(crate) enum EventQueue {
    Scan(ScanQueue),
    Heap(IndexedHeap),
}

impl EventQueue {
    /// A queue of `keys.len()` items with these keys (at most u32::MAX items).
    pub(crate) fn new(keys: Vec<u128>) -> Self {
        if keys.len() <= SCAN_LIMIT {
            EventQueue::Scan(ScanQueue::new(keys))
        } else {
            EventQueue::Heap(IndexedHeap::new(keys))
        }
    }

    /// The item with the least key, and that key.
    #[inline]
    pub(crate) fn top(&self) -> Option<(usize, u128)> {
        match self {
            EventQueue::Scan(q) => q.top(),
            EventQueue::Heap(h) => h.top(),
        }
    }

    /// Changes item i's key.
    #[inline]
    pub(crate) fn update(&mut self, i: usize, k: u128) {
        match self {
            EventQueue::Scan(q) => q.update(i, k),
            EventQueue::Heap(h) => h.update(i, k),
        }
    }
}

/// The items `0..n` and their keys, with the item of the least key
/// remembered: a key that falls below it takes its place, and when its own
/// key grows the keys are scanned again. The scan reads the keys' times
/// alone (their high 64 bits), kept in the order of the keys' ranks (their
/// low 32 bits), and takes the first least without a branch on the data:
/// the same item as the least key, since keys are distinct.
pub(crate) struct ScanQueue {
    /// `keys[i]`: item i's key.
    keys: Vec<u128>,
    /// The keys' times in rank order: `times[p]` is item `items[p]`'s.
    times: Vec<u64>,
    /// The items in the order of their ranks.
    items: Vec<u32>,
    /// `place[i]`: where item i's time is in `times`.
    place: Vec<u32>,
    /// Where the item with the least key is in `times` (0 when there is none).
    least: usize,
}

impl ScanQueue {
    /// A queue of `keys.len()` items with these keys (at most
    /// [`SCAN_LIMIT`], so the indices fit in u32).
    pub(crate) fn new(keys: Vec<u128>) -> Self {
        let mut items: Vec<u32> = (0..keys.len() as u32).collect();
        // By rank; equal ranks (which distinct keys of one time rule out)
        // by index.
        items.sort_by_key(|&i| (keys[i as usize] as u32, i));
        let mut place = vec![0; keys.len()];
        for (p, &i) in items.iter().enumerate() {
            place[i as usize] = p as u32;
        }
        let times = items
            .iter()
            .map(|&i| (keys[i as usize] >> 32) as u64)
            .collect();
        let mut q = ScanQueue {
            keys,
            times,
            items,
            place,
            least: 0,
        };
        q.rescan();
        q
    }

    /// The item with the least key, and that key.
    #[inline]
    pub(crate) fn top(&self) -> Option<(usize, u128)> {
        let i = *self.items.get(self.least)? as usize;
        Some((i, self.keys[i]))
    }

    /// Changes item i's key.
    #[inline(always)]
    pub(crate) fn update(&mut self, i: usize, k: u128) {
        let old = self.keys[i];
        if k == old {
            return;
        }
        self.keys[i] = k;
        let p = self.place[i] as usize;
        self.times[p] = (k >> 32) as u64;
        if p == self.least {
            if k > old {
                self.rescan();
            }
        } else if k < self.keys[self.items[self.least] as usize] {
            self.least = p;
        }
    }

    /// Finds the item with the least key: the first least time in rank
    /// order.
    #[inline(never)]
    fn rescan(&mut self) {
        let mut least = 0;
        let mut time = u64::MAX;
        for (p, &t) in self.times.iter().enumerate() {
            let lower = t < time;
            least = std::hint::select_unpredictable(lower, p, least);
            time = std::hint::select_unpredictable(lower, t, time);
        }
        self.least = least;
    }
}

/// An indexed binary min-heap over the items `0..n`: every item is always in
/// the heap, and its key can be changed in O(log n).
pub(crate) struct IndexedHeap {
    /// Heap order: `heap[0]` has the least key.
    heap: Vec<u32>,
    /// `pos[i]`: where item i sits in `heap`.
    pos: Vec<u32>,
    /// `keys[i]`: item i's key.
    keys: Vec<u128>,
}

impl IndexedHeap {
    /// A heap of `keys.len()` items with these keys (at most u32::MAX items).
    pub(crate) fn new(keys: Vec<u128>) -> Self {
        let n = keys.len();
        // The coupled model has at most u32::MAX components (CoupledBuilder checks).
        let heap: Vec<u32> = (0..n as u32).collect();
        let pos = heap.clone();
        let mut h = IndexedHeap { heap, pos, keys };
        for at in (0..n / 2).rev() {
            h.sift_down(at);
        }
        h
    }

    /// The item with the least key, and that key.
    #[inline]
    pub(crate) fn top(&self) -> Option<(usize, u128)> {
        self.heap
            .first()
            .map(|&i| (i as usize, self.keys[i as usize]))
    }

    /// Changes item i's key.
    #[inline]
    pub(crate) fn update(&mut self, i: usize, k: u128) {
        let old = self.keys[i];
        if k == old {
            return;
        }
        self.keys[i] = k;
        let at = self.pos[i] as usize;
        if k < old {
            self.sift_up(at)
        } else {
            self.sift_down(at)
        }
    }

    #[inline]
    fn sift_up(&mut self, mut at: usize) {
        let item = self.heap[at];
        let k = self.keys[item as usize];
        while at > 0 {
            let parent = (at - 1) / 2;
            let p = self.heap[parent];
            if self.keys[p as usize] <= k {
                break;
            }
            self.heap[at] = p;
            self.pos[p as usize] = at as u32;
            at = parent;
        }
        self.heap[at] = item;
        self.pos[item as usize] = at as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut at: usize) {
        let n = self.heap.len();
        let item = self.heap[at];
        let k = self.keys[item as usize];
        loop {
            let left = 2 * at + 1;
            if left >= n {
                break;
            }
            let right = left + 1;
            let mut child = left;
            if right < n
                && self.keys[self.heap[right] as usize] < self.keys[self.heap[left] as usize]
            {
                child = right;
            }
            let c = self.heap[child];
            if self.keys[c as usize] >= k {
                break;
            }
            self.heap[at] = c;
            self.pos[c as usize] = at as u32;
            at = child;
        }
        self.heap[at] = item;
        self.pos[item as usize] = at as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_order_by_time_then_rank() {
        assert!(key(1.0, 5) < key(2.0, 0));
        assert!(key(1.0, 0) < key(1.0, 1));
        assert!(key(0.0, 3) < key(1e-300, 0));
        assert!(key(1e300, u32::MAX) < key(f64::INFINITY, 0));
        assert_eq!(key(-0.0, 2), key(0.0, 2));
        assert_eq!(key_time(key(3.25, 7)), 3.25);
    }

    #[test]
    fn queues_keep_the_least_key_on_top_through_updates() {
        // Both kinds of queue, against a scan, on the same walk of updates,
        // with the ranks in the items' order and reversed.
        let sizes = [1u32, 2, 13, SCAN_LIMIT as u32, SCAN_LIMIT as u32 + 1, 37];
        for (n, reversed) in sizes.into_iter().flat_map(|n| [(n, false), (n, true)]) {
            let rank = |i: u32| if reversed { n - 1 - i } else { i };
            let mut keys: Vec<u128> = (0..n).map(|i| key(f64::from(i % 5), rank(i))).collect();
            let mut q = EventQueue::new(keys.clone());
            assert_eq!(matches!(q, EventQueue::Scan(_)), n as usize <= SCAN_LIMIT);
            let mut x: u64 = 0x2545_f491_4f6c_dd1d;
            for _ in 0..5000 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let i = (x % u64::from(n)) as usize;
                let t = if x.is_multiple_of(11) {
                    f64::INFINITY
                } else {
                    ((x >> 20) % 100) as f64
                };
                keys[i] = key(t, rank(i as u32));
                q.update(i, keys[i]);
                let least = (0..n as usize)
                    .min_by_key(|&j| keys[j])
                    .map(|j| (j, keys[j]));
                assert_eq!(q.top(), least);
            }
        }
        assert_eq!(EventQueue::new(Vec::new()).top(), None);
    }
}
