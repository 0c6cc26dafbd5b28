//! Every node's world snapshot in one arena, lossless and smaller than the snapshots themselves: a node's
//! snapshot is stored as its XOR with its parent's (a bit mask of the bytes that differ, then those bytes),
//! and whole at every `KEY_EVERY`-th depth and wherever the difference is not smaller; reading one back
//! applies at most `KEY_EVERY - 1` differences to the nearest whole one above it. A 6 v 6 snapshot of 861
//! bytes takes ~600 (the bodies that stand still and the high bytes of the floats that move repeat).
//! Records live in chunks of `CHUNK_BYTES`, each allocated once (no doubling).

use std::sync::Mutex;

pub const KEY_EVERY: i32 = 8;
pub const CHUNK_BYTES: usize = 1 << 18;
const KEY: u64 = 1 << 63;

#[derive(Debug)]
pub struct Arena {
    pub len: usize,
    chunks: Vec<Vec<u8>>,
    /// per node: chunk index << 32 | offset, the top bit set for a whole snapshot
    loc: Vec<u64>,
    /// the latest snapshots read or added, whole (the parent of the next node is nearly always one)
    cache: Mutex<[(i32, Vec<u8>); 2]>,
    /// scratch for encoding: the parent's snapshot, the record
    base: Vec<u8>,
    rec: Vec<u8>,
}

impl Clone for Arena {
    fn clone(&self) -> Self {
        Arena {
            len: self.len,
            chunks: self.chunks.clone(),
            loc: self.loc.clone(),
            cache: Mutex::new(self.cache.lock().expect("the cache").clone()),
            base: Vec::new(),
            rec: Vec::new(),
        }
    }
}

impl Arena {
    pub fn new(root: &[u8]) -> Self {
        let mut a = Arena {
            len: root.len(),
            chunks: Vec::new(),
            loc: Vec::new(),
            cache: Mutex::new([(-1, Vec::new()), (-1, Vec::new())]),
            base: Vec::new(),
            rec: Vec::new(),
        };
        let at = a.put(root);
        a.loc.push(at | KEY);
        a
    }

    fn mask_len(&self) -> usize {
        self.len.div_ceil(8)
    }

    /// Room for `n` bytes: a record never straddles two chunks.
    fn put(&mut self, bytes: &[u8]) -> u64 {
        let need = bytes.len();
        let full = self.chunks.last().is_none_or(|c| c.len() + need > c.capacity());
        if full {
            self.chunks.push(Vec::with_capacity(CHUNK_BYTES.max(need)));
        }
        let k = self.chunks.len() - 1;
        let c = &mut self.chunks[k];
        let off = c.len();
        c.extend_from_slice(bytes);
        ((k as u64) << 32) | off as u64
    }

    fn record(&self, j: usize) -> (bool, &[u8]) {
        let l = self.loc[j];
        let c = &self.chunks[((l & !KEY) >> 32) as usize];
        let off = (l & 0xffff_ffff) as usize;
        if l & KEY != 0 {
            return (true, &c[off..off + self.len]);
        }
        let m = self.mask_len();
        let n: usize = c[off..off + m].iter().map(|b| b.count_ones() as usize).sum();
        (false, &c[off..off + m + n])
    }

    fn apply(&self, delta: &[u8], out: &mut [u8]) {
        let m = self.mask_len();
        let (mask, mut bytes) = delta.split_at(m);
        for (k, &bits) in mask.iter().enumerate() {
            let mut b = bits;
            while b != 0 {
                let t = b.trailing_zeros() as usize;
                out[8 * k + t] ^= bytes[0];
                bytes = &bytes[1..];
                b &= b - 1;
            }
        }
    }

    fn cached(&self, j: i32, out: &mut Vec<u8>) -> bool {
        let c = self.cache.lock().expect("the cache");
        for (k, v) in c.iter() {
            if *k == j {
                out.clear();
                out.extend_from_slice(v);
                return true;
            }
        }
        false
    }

    fn remember(&self, slot: usize, j: i32, snap: &[u8]) {
        let mut c = self.cache.lock().expect("the cache");
        c[slot].0 = j;
        c[slot].1.clear();
        c[slot].1.extend_from_slice(snap);
    }

    /// Node j's snapshot into `out` (`parent` gives each node's parent).
    pub fn read(&self, j: usize, parent: &[i32], out: &mut Vec<u8>) {
        if self.cached(j as i32, out) {
            return;
        }
        let mut down = Vec::new();
        let mut k = j;
        loop {
            let (key, rec) = self.record(k);
            if key {
                out.clear();
                out.extend_from_slice(rec);
                break;
            }
            down.push(k);
            k = parent[k] as usize;
            if self.cached(k as i32, out) {
                break;
            }
        }
        for &n in down.iter().rev() {
            let (_, rec) = self.record(n);
            self.apply(rec, out);
        }
        self.remember(1, j as i32, out);
    }

    /// Add node j = the next index (child of `p` at depth `depth`) with snapshot `snap`.
    pub fn push(&mut self, p: usize, depth: i32, snap: &[u8], parent: &[i32]) {
        let j = self.loc.len() as i32;
        let whole = depth % KEY_EVERY == 0;
        let mut at = None;
        if !whole {
            let mut base = std::mem::take(&mut self.base);
            let mut rec = std::mem::take(&mut self.rec);
            self.read(p, parent, &mut base);
            encode(snap, &base, &mut rec);
            if rec.len() < self.len {
                at = Some(self.put(&rec));
            }
            self.base = base;
            self.rec = rec;
        }
        let at = match at {
            Some(a) => a,
            None => self.put(snap) | KEY,
        };
        self.loc.push(at);
        self.remember(0, j, snap);
    }

    pub fn nbytes(&self) -> usize {
        let c = self.cache.lock().expect("the cache");
        self.chunks.iter().map(|c| c.capacity()).sum::<usize>()
            + 24 * self.chunks.capacity()
            + 8 * self.loc.capacity()
            + c.iter().map(|(_, v)| v.capacity()).sum::<usize>()
    }
}

/// `rec` = the bit mask of the bytes where `snap` and `base` differ (bit t of byte k: byte 8k+t), then the
/// XOR of each of those bytes in order. Branch-free per byte (about half the bytes of a moving body differ:
/// a branch per byte would be mispredicted half the time).
fn encode(snap: &[u8], base: &[u8], rec: &mut Vec<u8>) {
    let n = snap.len();
    let m = n.div_ceil(8);
    rec.clear();
    rec.resize(m + n, 0);
    let (mask, out) = rec.split_at_mut(m);
    let mut pos = 0usize;
    for (k, bits) in mask.iter_mut().enumerate() {
        let lo = 8 * k;
        let hi = (lo + 8).min(n);
        let mut b = 0u8;
        for (t, (a, c)) in snap[lo..hi].iter().zip(&base[lo..hi]).enumerate() {
            let x = a ^ c;
            let nz = (x != 0) as u8;
            out[pos] = x;
            pos += nz as usize;
            b |= nz << t;
        }
        *bits = b;
    }
    rec.truncate(m + pos);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_snapshot_reads_back_exactly() {
        // a tree of 2,000 nodes with random parents and snapshots that change a few bytes per edge
        let len = 861;
        let mut state: u64 = 12345;
        let mut rnd = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as usize
        };
        let root: Vec<u8> = (0..len).map(|i| (i * 7) as u8).collect();
        let mut a = Arena::new(&root);
        let mut snaps = vec![root];
        let mut parent = vec![-1i32];
        let mut depth = vec![0i32];
        for j in 1..2000 {
            let p = if j % 3 == 0 { rnd() % j } else { j - 1 };
            let mut s = snaps[p].clone();
            for _ in 0..rnd() % 300 {
                let i = rnd() % len;
                s[i] = rnd() as u8;
            }
            parent.push(p as i32);
            depth.push(depth[p] + 1);
            a.push(p, depth[j], &s, &parent);
            snaps.push(s);
        }
        let mut out = Vec::new();
        for j in (0..2000).rev().step_by(7).chain(0..2000) {
            a.read(j, &parent, &mut out);
            assert_eq!(out, snaps[j], "node {j}");
        }
        assert!(a.nbytes() < 2000 * len * 3 / 4);
    }
}
