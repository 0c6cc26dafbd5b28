//! Every node's world snapshot in one arena, lossless and smaller than the snapshots themselves: a node's
//! snapshot is stored as a difference, word by word (8 bytes: a snapshot is mostly f64s), and whole at every
//! `KEY_EVERY`-th depth and wherever the difference is not smaller; reading one back applies at most
//! `KEY_EVERY - 1` differences to the nearest whole one above it. The difference is the XOR with a prediction
//! of each word: the parent's extrapolated from the grandparent's (2 p - g of the bits as integers: for a
//! float, about its linear extrapolation - a position moves on at its speed, a speed changes at its
//! acceleration), or the parent's itself below a whole snapshot and in the padded last word. A difference is a bit mask of the
//! words that differ, a nibble per such word (how many of its low bytes are not zero: the sign, exponent and
//! high mantissa of a well-predicted float repeat), then those low bytes. A 6 v 6 snapshot of 861 bytes takes
//! ~480 (a byte mask per byte of the XOR with the parent took ~595). Records live in chunks of `CHUNK_BYTES`,
//! each allocated once (no doubling). A prediction is integer arithmetic, the same when writing and reading:
//! reading gives back the very bytes written.

use std::sync::Mutex;

pub const KEY_EVERY: i32 = 16;
pub const CHUNK_BYTES: usize = 1 << 18;
const KEY: u64 = 1 << 63;
/// the record is the XOR with the extrapolation from the parent and grandparent (else with the parent)
const EXTRA: u64 = 1 << 62;
const FLAGS: u64 = KEY | EXTRA;

/// The latest snapshots whole: the two newest added (a forced chain adds the child of the newest, which
/// needs it and its parent) and the last read with its parent (a selected node's child needs those).
#[derive(Clone, Debug)]
struct Cache {
    added: [(i32, Vec<u8>); 2],
    read: [(i32, Vec<u8>); 2],
}

impl Cache {
    fn new() -> Self {
        Cache { added: [(-1, Vec::new()), (-1, Vec::new())], read: [(-1, Vec::new()), (-1, Vec::new())] }
    }

    fn find(&self, j: i32) -> Option<&[u8]> {
        if j < 0 {
            return None;
        }
        self.added.iter().chain(self.read.iter()).find(|(k, _)| *k == j).map(|(_, v)| v.as_slice())
    }
}

#[derive(Debug)]
pub struct Arena {
    pub len: usize,
    chunks: Vec<Vec<u8>>,
    /// per node: chunk index << 32 | offset, bit 63 set for a whole snapshot, bit 62 for an extrapolated one
    loc: Vec<u64>,
    cache: Mutex<Cache>,
    scratch: Scratch,
}

/// Buffers of `push`, kept between calls: a snapshot read, the prediction's words (the parent's, the
/// grandparent's, the extrapolation), the new snapshot's words, the record.
#[derive(Debug, Default)]
struct Scratch {
    bytes: Vec<u8>,
    base: Vec<u64>,
    grand: Vec<u64>,
    pred: Vec<u64>,
    snap: Vec<u64>,
    rec: Vec<u8>,
}

impl Clone for Arena {
    fn clone(&self) -> Self {
        Arena {
            len: self.len,
            chunks: self.chunks.clone(),
            loc: self.loc.clone(),
            cache: Mutex::new(self.cache.lock().expect("the cache").clone()),
            scratch: Scratch::default(),
        }
    }
}

/// `bytes` as little-endian 8-byte words into `out` (the last one padded with zeros).
fn to_words(bytes: &[u8], out: &mut Vec<u64>) {
    out.clear();
    let mut it = bytes.chunks_exact(8);
    for c in &mut it {
        out.push(u64::from_le_bytes(c.try_into().expect("8 bytes")));
    }
    let rest = it.remainder();
    if !rest.is_empty() {
        let mut b = [0u8; 8];
        b[..rest.len()].copy_from_slice(rest);
        out.push(u64::from_le_bytes(b));
    }
}

/// The words back as `len` bytes into `out`.
fn to_bytes(words: &[u64], len: usize, out: &mut Vec<u8>) {
    out.clear();
    for w in words {
        out.extend_from_slice(&w.to_le_bytes());
    }
    out.truncate(len);
}

/// The prediction of node j's snapshot from its parent's words `p` and grandparent's `g`: each whole word as
/// the integer 2 p - g (wrapping; for a float whose sign and exponent stay, about the value's linear
/// extrapolation, in integer arithmetic: exact and alike on every machine, whatever the floating-point
/// modes), a padded last word the parent's. `whole`: the number of whole words.
#[inline]
fn extrapolate(p: &[u64], g: &[u64], whole: usize, out: &mut Vec<u64>) {
    out.clear();
    out.extend(p[..whole].iter().zip(&g[..whole]).map(|(a, b)| a.wrapping_mul(2).wrapping_sub(*b)));
    out.extend_from_slice(&p[whole..]);
}

/// XOR the difference `delta` (`encode`'s) into the prediction `out` (words).
#[inline]
fn apply(delta: &[u8], out: &mut [u64]) {
    let m = out.len().div_ceil(8);
    let (mask, rest) = delta.split_at(m);
    let changed: usize = mask.iter().map(|b| b.count_ones() as usize).sum();
    let (nibbles, bytes) = rest.split_at(changed.div_ceil(2));
    let mut at = 0usize;
    let mut q = 0usize;
    for (k, &bits) in mask.iter().enumerate() {
        let mut b = bits;
        while b != 0 {
            let w = 8 * k + b.trailing_zeros() as usize;
            let n = ((nibbles[q >> 1] >> (4 * (q & 1))) & 15) as usize + 1;
            q += 1;
            let mut x = [0u8; 8];
            x[..n].copy_from_slice(&bytes[at..at + n]);
            at += n;
            out[w] ^= u64::from_le_bytes(x);
            b &= b - 1;
        }
    }
}

impl Arena {
    pub fn new(root: &[u8]) -> Self {
        let mut a = Arena {
            len: root.len(),
            chunks: Vec::new(),
            loc: Vec::new(),
            cache: Mutex::new(Cache::new()),
            scratch: Scratch::default(),
        };
        let at = a.put(root);
        a.loc.push(at | KEY);
        a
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

    /// Room for `extra` more nodes' locations.
    pub fn reserve(&mut self, extra: usize) {
        self.loc.reserve_exact(extra);
    }

    #[inline]
    fn is_key(&self, j: usize) -> bool {
        self.loc[j] & KEY != 0
    }

    #[inline]
    fn is_extrapolated(&self, j: usize) -> bool {
        self.loc[j] & EXTRA != 0
    }

    /// Node j's record: the whole snapshot, or a difference (the chunk from the record on).
    fn record(&self, j: usize) -> &[u8] {
        let l = self.loc[j];
        let c = &self.chunks[((l & !FLAGS) >> 32) as usize];
        let off = (l & 0xffff_ffff) as usize;
        if l & KEY != 0 {
            &c[off..off + self.len]
        } else {
            &c[off..]
        }
    }

    /// Node j's snapshot into `out` (`parent` gives each node's parent).
    pub fn read(&self, j: usize, parent: &[i32], out: &mut Vec<u8>) {
        let mut cache = self.cache.lock().expect("the cache");
        if let Some(s) = cache.find(j as i32) {
            out.clear();
            out.extend_from_slice(s);
            return;
        }
        // up to where decoding can start: a whole snapshot, or a cached one (with its parent's if the node
        // below it is extrapolated)
        let mut down: Vec<usize> = Vec::with_capacity(KEY_EVERY as usize);
        let (mut cur, mut prev, mut next) = (Vec::new(), Vec::new(), Vec::new());
        let mut k = j;
        loop {
            if self.is_key(k) {
                to_words(self.record(k), &mut cur);
                break;
            }
            down.push(k);
            let pk = parent[k];
            if let Some(s) = cache.find(pk) {
                if !self.is_extrapolated(k) {
                    to_words(s, &mut cur);
                    break;
                }
                if let Some(g) = cache.find(parent[pk as usize]) {
                    to_words(s, &mut cur);
                    to_words(g, &mut prev);
                    break;
                }
            }
            k = pk as usize;
        }
        let whole = self.len / 8;
        for &n in down.iter().rev() {
            if self.is_extrapolated(n) {
                extrapolate(&cur, &prev, whole, &mut next);
            } else {
                next.clear();
                next.extend_from_slice(&cur);
            }
            apply(self.record(n), &mut next);
            std::mem::swap(&mut prev, &mut cur);
            std::mem::swap(&mut cur, &mut next);
        }
        to_bytes(&cur, self.len, out);
        let c = &mut *cache;
        c.read[0].0 = j as i32;
        c.read[0].1.clear();
        c.read[0].1.extend_from_slice(out);
        let known = !down.is_empty();
        c.read[1].0 = if known { parent[j] } else { -1 };
        if known {
            to_bytes(&prev, self.len, &mut c.read[1].1);
        }
    }

    /// Add node j = the next index (child of `p` at depth `depth`) with snapshot `snap`.
    pub fn push(&mut self, p: usize, depth: i32, snap: &[u8], parent: &[i32]) {
        let j = self.loc.len() as i32;
        let whole = depth % KEY_EVERY == 0;
        let mut at = None;
        if !whole {
            let mut sc = std::mem::take(&mut self.scratch);
            self.read(p, parent, &mut sc.bytes);
            to_words(&sc.bytes, &mut sc.base);
            let extra = !self.is_key(p);
            if extra {
                // the grandparent: above a difference there is one (the root is whole)
                self.read(parent[p] as usize, parent, &mut sc.bytes);
                to_words(&sc.bytes, &mut sc.grand);
                extrapolate(&sc.base, &sc.grand, self.len / 8, &mut sc.pred);
                std::mem::swap(&mut sc.base, &mut sc.pred);
            }
            to_words(snap, &mut sc.snap);
            encode(&sc.snap, &sc.base, &mut sc.rec);
            if sc.rec.len() < self.len {
                at = Some(self.put(&sc.rec) | if extra { EXTRA } else { 0 });
            }
            self.scratch = sc;
        }
        let at = match at {
            Some(a) => a,
            None => self.put(snap) | KEY,
        };
        self.loc.push(at);
        let c = self.cache.get_mut().expect("the cache");
        c.added.swap(0, 1);
        c.added[0].0 = j;
        c.added[0].1.clear();
        c.added[0].1.extend_from_slice(snap);
    }

    /// (bytes of the records, of the chunks' room not yet used, of the per-node locations, whole records)
    pub fn parts(&self) -> (usize, usize, usize, usize) {
        let used: usize = self.chunks.iter().map(|c| c.len()).sum();
        let room: usize = self.chunks.iter().map(|c| c.capacity()).sum::<usize>() - used;
        let keys = self.loc.iter().filter(|&&l| l & KEY != 0).count();
        (used, room, 8 * self.loc.capacity(), keys)
    }

    pub fn nbytes(&self) -> usize {
        let c = self.cache.lock().expect("the cache");
        self.chunks.iter().map(|c| c.capacity()).sum::<usize>()
            + 24 * self.chunks.capacity()
            + 8 * self.loc.capacity()
            + c.added.iter().chain(c.read.iter()).map(|(_, v)| v.capacity()).sum::<usize>()
    }
}

/// `rec` = the difference of `snap` from the prediction `base`: the bit mask of the 8-byte words that differ
/// (bit t of byte k: word 8k+t; the last word padded with zeros), a nibble per such word in order (its low
/// nibble first: the number of its low bytes, 1 to 8, up to the highest that differs, less one), then those
/// bytes of each word's XOR, little-endian.
fn encode(snap: &[u64], base: &[u64], rec: &mut Vec<u8>) {
    let nw = snap.len();
    let m = nw.div_ceil(8);
    let changed = snap.iter().zip(base).filter(|(a, b)| a != b).count();
    rec.clear();
    rec.resize(m + changed.div_ceil(2), 0);
    let mut q = 0usize;
    for (w, (a, b)) in snap.iter().zip(base).enumerate() {
        let x = a ^ b;
        if x == 0 {
            continue;
        }
        rec[w >> 3] |= 1 << (w & 7);
        let k = 8 - (x.leading_zeros() / 8) as usize;
        rec[m + (q >> 1)] |= ((k - 1) as u8) << (4 * (q & 1));
        q += 1;
        rec.extend_from_slice(&x.to_le_bytes()[..k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree of `n` nodes with random parents whose snapshots change a few bytes and move some floats along
    /// per edge (as positions and speeds do), NaNs and infinities among them: (parents, depths, snapshots).
    fn random_tree(n: usize, len: usize, seed: u64) -> (Vec<i32>, Vec<i32>, Vec<Vec<u8>>) {
        let mut state: u64 = seed;
        let mut rnd = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as usize
        };
        let root: Vec<u8> = (0..len).map(|i| (i * 7) as u8).collect();
        let mut snaps = vec![root];
        let mut parent = vec![-1i32];
        let mut depth = vec![0i32];
        for j in 1..n {
            let p = if j % 3 == 0 { rnd() % j } else { j - 1 };
            let mut s = snaps[p].clone();
            for _ in 0..rnd() % 300 {
                let i = rnd() % len;
                s[i] = rnd() as u8;
            }
            for w in 0..len / 8 {
                if rnd() % 3 == 0 {
                    let r = 8 * w..8 * w + 8;
                    let x = f64::from_le_bytes(s[r.clone()].try_into().unwrap());
                    let v = match rnd() % 50 {
                        0 => f64::NAN,
                        1 => f64::INFINITY,
                        2 => -0.0,
                        _ => x + (rnd() % 1000) as f64 * 1e-6,
                    };
                    s[r].copy_from_slice(&v.to_le_bytes());
                }
            }
            parent.push(p as i32);
            depth.push(depth[p] + 1);
            snaps.push(s);
        }
        (parent, depth, snaps)
    }

    #[test]
    fn every_snapshot_reads_back_exactly() {
        let len = 861;
        let (parent, depth, snaps) = random_tree(2000, len, 12345);
        let mut a = Arena::new(&snaps[0]);
        for j in 1..snaps.len() {
            a.push(parent[j] as usize, depth[j], &snaps[j], &parent[..=j]);
            if j % 5 == 0 {
                // reads in between (the cache of the last read and its parent) change nothing written
                let mut out = Vec::new();
                a.read(j / 2, &parent[..=j], &mut out);
                assert_eq!(out, snaps[j / 2], "node {} read while adding", j / 2);
            }
        }
        let mut out = Vec::new();
        for j in (0..2000).rev().step_by(7).chain(0..2000) {
            a.read(j, &parent, &mut out);
            assert_eq!(out, snaps[j], "node {j}");
        }
        let stored: usize = a.chunks.iter().map(|c| c.len()).sum();
        assert!(stored < 2000 * len * 9 / 10, "{stored} bytes");
    }

    #[test]
    fn a_steadily_moving_float_costs_its_mask_bit() {
        // positions moving at a constant speed: the extrapolation is exact, each word costs its mask bit
        let len = 8 * 12;
        let snap = |t: f64| -> Vec<u8> { (0..12).flat_map(|k| (1.5 + k as f64 + 0.01 * t).to_le_bytes()).collect() };
        let mut a = Arena::new(&snap(0.0));
        let mut parent = vec![-1i32];
        for j in 1..15 {
            parent.push(j - 1);
            a.push(j as usize - 1, j, &snap(j as f64), &parent);
        }
        let bytes: usize = a.chunks.iter().map(|c| c.len()).sum();
        let mut out = Vec::new();
        for j in 0..15 {
            a.read(j, &parent, &mut out);
            assert_eq!(out, snap(j as f64));
        }
        assert!(bytes < 2 * len + 14 * 12, "{bytes} bytes");
    }
}
