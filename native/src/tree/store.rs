//! The planner tree's node storage as flat columns (runtime/planner/tree.py's `Tree`, its numbers): parent,
//! depth, chain, decisions, children, first child, score, flags, every node's world snapshot in one arena
//! (all snapshots of a world have one length), the free sets, the BK-BGT counters and the progressive
//! widening bookkeeping (each node's decision, frames below each decision, each decision's children).
//! Tactic states, actions and state switches stay with the Python tree (objects, kept at few nodes).

use std::collections::HashMap;

use super::arena::Arena;

pub const BUSY: u8 = 1;
pub const STOCHASTIC: u8 = 2;
pub const EXHAUSTED: u8 = 4;
/// The edge into the node keeps its actions (it drew, or the tree keeps everything): never replayed.
pub const KEPT_ACT: u8 = 8;

/// A set of node indices with O(1) add, discard and uniform choice (tree.py's `IndexedSet`: the same order
/// of `items` after the same operations, so a choice picks the same node).
#[derive(Default, Clone, Debug)]
pub struct IndexSet {
    pub items: Vec<i32>,
    pos: Vec<i32>, // per node: its index in items, -1 if absent
}

impl IndexSet {
    #[inline]
    pub fn contains(&self, x: i32) -> bool {
        (x as usize) < self.pos.len() && self.pos[x as usize] >= 0
    }

    #[inline]
    pub fn add(&mut self, x: i32) {
        let u = x as usize;
        if u >= self.pos.len() {
            // to the node itself: the Vec's own growth amortizes, and room it reserved stays untouched
            self.pos.resize(u + 1, -1);
        }
        if self.pos[u] < 0 {
            self.pos[u] = self.items.len() as i32;
            self.items.push(x);
        }
    }

    #[inline]
    pub fn discard(&mut self, x: i32) {
        if !self.contains(x) {
            return;
        }
        let i = self.pos[x as usize];
        self.pos[x as usize] = -1;
        let last = self.items.pop().expect("a member");
        if last != x {
            self.items[i as usize] = last;
            self.pos[last as usize] = i;
        }
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.items.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// `items[int(u * len(items))]` for a draw u in [0, 1), as tree.py computes it.
    #[inline]
    pub fn choice(&self, u: f64) -> i32 {
        self.items[(u * self.items.len() as f64) as usize]
    }

    pub fn nbytes(&self) -> usize {
        4 * (self.items.capacity() + self.pos.capacity())
    }

    /// Room for nodes up to index `n - 1` (`NodeStore::reserve`).
    fn reserve(&mut self, n: usize) {
        self.pos.reserve_exact(n.saturating_sub(self.pos.len()));
    }
}

/// What adding a node says to the Python side about its kept tactic states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Added {
    pub node: i32,
    /// keep the child's tactic states (it may be expanded again, cannot be replayed, or is a checkpoint)
    pub keep_ctrl: bool,
    /// drop the parent's tactic states (never expanded again: replayable from its own parent)
    pub drop_parent_ctrl: bool,
}

#[derive(Clone, Debug)]
pub struct NodeStore {
    pub parent: Vec<i32>,
    pub depth: Vec<i32>,
    pub chain: Vec<i32>,
    pub decisions: Vec<i32>,
    pub children: Vec<i32>,
    pub first_child: Vec<i32>,
    pub score: Vec<f64>,
    pub flags: Vec<u8>,
    pub snap_len: usize,
    /// every node's snapshot (arena.rs: differences to the parent's, whole every few depths)
    pub snaps: Arena,
    pub free_leaves: IndexSet,
    pub free_internal: IndexSet,
    pub leaf_depth_sum: i64,
    pub n_leaves: i64,
    pub n_internal: i64,
    pub internal_children: i64,
    /// per node: its nearest decision ancestor (-1: none); per node: frames below it (when a decision)
    pub zone: Vec<i32>,
    pub below: Vec<u32>,
    /// per decision: its children in the order they were added
    pub kids: HashMap<i32, Vec<i32>>,
    pub max_continuation: i32,
    pub checkpoint: i32,
    pub keep_all: bool,
    pub through: bool,
    /// BK-RRT's metric features, `dim` per node (0: none kept)
    pub dim: usize,
    pub feat: Vec<f64>,
}

impl NodeStore {
    /// A tree of its root: the root's snapshot and heuristic score.
    pub fn new(root_snap: &[u8], root_score: f64, max_continuation: i32, checkpoint: i32, keep_all: bool) -> Self {
        let mut s = NodeStore {
            parent: vec![-1],
            depth: vec![0],
            chain: vec![0],
            decisions: vec![0],
            children: vec![0],
            first_child: vec![-1],
            score: vec![root_score],
            flags: vec![0],
            snap_len: root_snap.len(),
            snaps: Arena::new(root_snap),
            free_leaves: IndexSet::default(),
            free_internal: IndexSet::default(),
            leaf_depth_sum: 0,
            n_leaves: 1,
            n_internal: 0,
            internal_children: 0,
            zone: vec![-1],
            below: vec![0],
            kids: HashMap::new(),
            max_continuation,
            checkpoint,
            keep_all,
            through: false,
            dim: 0,
            feat: Vec::new(),
        };
        s.free_leaves.add(0);
        s
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// Room for a tree of `n` nodes in every per-node column (a search that knows its node budget): a fresh
    /// tree's columns get exactly that, once, instead of doubling up to it (whose copies leave the old
    /// columns' memory behind); a tree that outgrows its room by many small searches (the live planner's)
    /// still grows geometrically (at least twice its room), not by a copy per search.
    pub fn reserve(&mut self, n: usize) {
        if n <= self.parent.capacity() {
            return;
        }
        let n = n.max(2 * self.parent.capacity());
        let extra = n - self.len();
        for c in [&mut self.parent, &mut self.depth, &mut self.chain, &mut self.decisions, &mut self.children,
                  &mut self.first_child, &mut self.zone] {
            c.reserve_exact(extra);
        }
        self.below.reserve_exact(extra);
        self.score.reserve_exact(extra);
        self.flags.reserve_exact(extra);
        self.snaps.reserve(extra);
        self.free_leaves.reserve(n);
        self.free_internal.reserve(n);
        if self.dim > 0 {
            self.feat.reserve_exact(extra * self.dim);
        }
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    #[inline]
    pub fn has(&self, j: usize, flag: u8) -> bool {
        self.flags[j] & flag != 0
    }

    #[inline]
    pub fn set(&mut self, j: usize, flag: u8, on: bool) {
        if on {
            self.flags[j] |= flag;
        } else {
            self.flags[j] &= !flag;
        }
    }

    /// Node j's snapshot into `out`.
    #[inline]
    pub fn snap_into(&self, j: usize, out: &mut Vec<u8>) {
        self.snaps.read(j, &self.parent, out)
    }

    pub fn snap(&self, j: usize) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.snap_len);
        self.snap_into(j, &mut out);
        out
    }

    #[inline]
    pub fn selectable(&self, i: i32) -> bool {
        self.free_leaves.contains(i) || self.free_internal.contains(i)
    }

    /// Whether node n is root or lies below it.
    pub fn descends(&self, mut n: i32, root: i32) -> bool {
        let d = self.depth[root as usize];
        while self.depth[n as usize] > d {
            n = self.parent[n as usize];
        }
        n == root
    }

    pub fn drop_node(&mut self, i: i32) {
        self.free_leaves.discard(i);
        self.free_internal.discard(i);
    }

    pub fn resume(&mut self, j: i32) {
        let u = j as usize;
        if self.children[u] == 0 && !self.has(u, EXHAUSTED) {
            self.free_leaves.add(j);
        }
    }

    /// Forced continuation: keep extending node j (its tactics busy or the mode "decision", chain not at cap).
    pub fn continues(&self, j: i32) -> bool {
        let u = j as usize;
        if !(self.through || self.has(u, BUSY)) {
            return false;
        }
        self.chain[u] < self.max_continuation && !self.has(u, EXHAUSTED)
    }

    /// `Tree._first_expansion`: node i's first expansion drew (stochastic) or not (exhausted); returns
    /// whether its tactic states may be dropped.
    pub fn first_expansion(&mut self, i: i32, drew: bool) -> bool {
        let u = i as usize;
        if drew {
            self.set(u, STOCHASTIC, true);
            self.free_leaves.discard(i);
            self.free_internal.add(i);
            false
        } else {
            self.set(u, EXHAUSTED, true);
            self.free_leaves.discard(i);
            i != 0 && !self.has(u, KEPT_ACT) && self.depth[u] % self.checkpoint != 0 && !self.keep_all
        }
    }

    /// `Tree._add`'s numbers: child j of node i.
    pub fn add(&mut self, i: i32, snap: &[u8], busy: bool, drew: bool, past_horizon: bool, score: f64) -> Added {
        assert_eq!(snap.len(), self.snap_len, "a snapshot of another world");
        let u = i as usize;
        let j = self.len() as i32;
        let nc = self.children[u];
        let mut drop_parent_ctrl = false;
        let stoch;
        if nc == 0 {
            self.first_child[u] = j;
            if !self.has(u, STOCHASTIC) {
                if drew {
                    self.first_expansion(i, true);
                } else {
                    self.set(u, EXHAUSTED, true);
                    self.free_leaves.discard(i);
                    drop_parent_ctrl = i != 0
                        && self.depth[u] % self.checkpoint != 0
                        && !self.keep_all
                        && !self.has(u, KEPT_ACT);
                }
            }
            stoch = self.has(u, STOCHASTIC);
            if stoch {
                self.n_internal += 1;
                self.internal_children += 1;
                self.leaf_depth_sum += 1;
            }
        } else {
            stoch = self.has(u, STOCHASTIC);
            if stoch {
                self.internal_children += 1;
            }
            self.n_leaves += 1;
            self.leaf_depth_sum += (self.decisions[u] + stoch as i32) as i64;
        }
        self.children[u] = nc + 1;
        let cap = self.max_continuation;
        let chain = if busy || self.through { self.chain[u].rem_euclid(cap) + 1 } else { 0 };
        let d = self.depth[u] + 1;
        self.parent.push(i);
        self.depth.push(d);
        self.chain.push(chain);
        self.decisions.push(self.decisions[u] + stoch as i32);
        self.children.push(0);
        self.first_child.push(-1);
        self.score.push(score);
        let mut f = 0u8;
        if busy {
            f |= BUSY;
        }
        if past_horizon {
            f |= EXHAUSTED;
        }
        if drew || self.keep_all {
            f |= KEPT_ACT;
        }
        self.flags.push(f);
        self.snaps.push(u, d, snap, &self.parent);
        let free = !past_horizon && (chain >= cap || !(busy || self.through));
        let keep_ctrl = drew || free || self.keep_all || d % self.checkpoint == 0;
        if free {
            self.free_leaves.add(j);
        }
        // progressive widening: the child's decision (its parent if that drew) and the frames below it
        let z = if stoch {
            self.kids.entry(i).or_default().push(j);
            i
        } else {
            self.zone[u]
        };
        self.zone.push(z);
        self.below.push(0);
        if z >= 0 {
            self.below[z as usize] += 1;
        }
        if self.dim > 0 {
            self.feat.resize(self.len() * self.dim, 0.0);
        }
        Added { node: j, keep_ctrl, drop_parent_ctrl }
    }

    pub fn avg_leaf_depth(&self) -> f64 {
        if self.n_leaves != 0 {
            self.leaf_depth_sum as f64 / self.n_leaves as f64
        } else {
            0.0
        }
    }

    pub fn avg_branching(&self) -> f64 {
        if self.n_internal != 0 {
            self.internal_children as f64 / self.n_internal as f64
        } else {
            0.0
        }
    }

    pub fn path(&self, mut j: i32) -> Vec<i32> {
        let mut out = Vec::new();
        while j >= 0 {
            out.push(j);
            j = self.parent[j as usize];
        }
        out.reverse();
        out
    }

    /// Bytes held by part: [(name, bytes)] (the columns' capacity, the snapshot records, the arena's room not
    /// yet used and its per-node locations, the free sets, the decisions' children lists, BK-RRT's features).
    pub fn nbytes_parts(&self) -> Vec<(&'static str, usize)> {
        let i32s = self.parent.capacity()
            + self.depth.capacity()
            + self.chain.capacity()
            + self.decisions.capacity()
            + self.children.capacity()
            + self.first_child.capacity()
            + self.zone.capacity()
            + self.below.capacity();
        let kids: usize = self.kids.values().map(|v| 4 * v.capacity() + 48).sum::<usize>() + 16 * self.kids.capacity();
        let (used, room, loc, _) = self.snaps.parts();
        vec![
            ("columns", 4 * i32s + 8 * self.score.capacity() + self.flags.capacity()),
            ("snapshots", used),
            ("snapshot_room", room),
            ("snapshot_index", loc),
            ("free_sets", self.free_leaves.nbytes() + self.free_internal.nbytes()),
            ("widening", kids),
            ("features", 8 * self.feat.capacity()),
        ]
    }

    /// Bytes held (the columns' capacity, the arena, the free sets and the decisions' children lists).
    pub fn nbytes(&self) -> usize {
        let i32s = self.parent.capacity()
            + self.depth.capacity()
            + self.chain.capacity()
            + self.decisions.capacity()
            + self.children.capacity()
            + self.first_child.capacity()
            + self.zone.capacity()
            + self.below.capacity();
        let kids: usize = self.kids.values().map(|v| 4 * v.capacity() + 48).sum::<usize>() + 16 * self.kids.capacity();
        4 * i32s
            + 8 * self.score.capacity()
            + self.flags.capacity()
            + self.snaps.nbytes()
            + 8 * self.feat.capacity()
            + self.free_leaves.nbytes()
            + self.free_internal.nbytes()
            + kids
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indexed_set_moves_the_last_into_the_hole() {
        let mut s = IndexSet::default();
        for x in [3, 7, 1, 9] {
            s.add(x);
        }
        s.add(7);
        assert_eq!(s.items, vec![3, 7, 1, 9]);
        s.discard(7);
        assert_eq!(s.items, vec![3, 9, 1]);
        s.discard(42);
        assert!(s.contains(9) && !s.contains(7));
        assert_eq!(s.choice(0.999), 1);
        assert_eq!(s.choice(0.0), 3);
    }

    #[test]
    fn a_chain_of_busy_frames_is_not_free_until_its_cap() {
        let mut t = NodeStore::new(&[0u8; 4], 0.0, 3, 32, false);
        let mut i = 0;
        for k in 1..=4 {
            let a = t.add(i, &[k as u8; 4], true, false, false, -(k as f64));
            i = a.node;
            assert_eq!(t.chain[i as usize], (k - 1) % 3 + 1);
            assert_eq!(t.free_leaves.contains(i), k == 3, "frame {k}");
        }
        assert_eq!(t.path(i), vec![0, 1, 2, 3, 4]);
        assert!(t.has(0, EXHAUSTED) && !t.free_leaves.contains(0));
        assert_eq!(t.snap(2), vec![2u8; 4]);
        assert!(t.descends(4, 1) && !t.descends(1, 4));
    }

    #[test]
    fn a_reserved_tree_grows_to_its_budget_without_moving_a_column() {
        let mut t = NodeStore::new(&[0u8; 16], 0.0, 60, 32, false);
        t.reserve(500);
        let before = (t.parent.as_ptr(), t.score.as_ptr(), t.flags.as_ptr(), t.below.as_ptr(), t.free_leaves.pos.as_ptr());
        let caps = (t.parent.capacity(), t.score.capacity(), t.free_leaves.pos.capacity());
        let mut i = 0;
        for k in 1..500 {
            i = t.add(if k % 7 == 0 { 0 } else { i }, &[k as u8; 16], false, k % 3 == 0, false, 0.0).node;
        }
        assert_eq!(t.len(), 500);
        assert_eq!(caps, (500, 500, 500));
        assert_eq!(before, (t.parent.as_ptr(), t.score.as_ptr(), t.flags.as_ptr(), t.below.as_ptr(), t.free_leaves.pos.as_ptr()));
        // many small searches on a grown tree: room at least doubles, not one copy per search
        let mut grows = 0;
        for k in 0..100 {
            let cap = t.parent.capacity();
            t.reserve(t.len() + 10);
            grows += (t.parent.capacity() != cap) as i32;
            for _ in 0..10 {
                i = t.add(i, &[k as u8; 16], false, false, false, 0.0).node;
            }
        }
        assert_eq!(t.len(), 1500);
        assert!(grows <= 2, "{grows} reallocations");
    }

    #[test]
    fn decisions_count_their_frames_and_children() {
        let mut t = NodeStore::new(&[0u8; 2], 0.0, 60, 32, false);
        let a = t.add(0, &[1, 1], false, true, false, 0.0); // the root drew: a decision
        let b = t.add(0, &[2, 2], false, true, false, 0.0);
        let c = t.add(a.node, &[3, 3], false, false, false, 0.0);
        assert!(t.has(0, STOCHASTIC) && t.free_internal.contains(0));
        assert_eq!(t.kids[&0], vec![a.node, b.node]);
        assert_eq!(t.zone[c.node as usize], 0);
        assert_eq!(t.below[0], 3);
        assert_eq!((t.n_internal, t.internal_children, t.n_leaves), (1, 2, 2));
        assert_eq!(t.leaf_depth_sum, 2);
    }
}
