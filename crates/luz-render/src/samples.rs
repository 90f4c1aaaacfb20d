//! Which of a pixel's sample indices a render takes, so that a frame can be split across
//! processes and machines and merged back exactly.
//!
//! Sample k of pixel (x, y) is the same whichever process renders it: its random stream is
//! (seed, pixel, k), and the stratified samplers build their sets over a declared total, so
//! sample k is element k mod N of set k / N however the indices are shared out. A render of
//! indices A..B is therefore, sample for sample, that part of the render of 0..total, and parts
//! that cover 0..total between them sum to the single render.
//!
//! How parts share the indices:
//! - a known total T (`--spp`, or the scene's `sample_count`): part K of N takes the contiguous
//!   range ⌊K·T/N⌋..⌊(K+1)·T/N⌋; `--samples A..B` takes A..B;
//! - no total (a `--time` budget): the indices form sets of S samples (S = the stratified set
//!   size of the scene's `sample_count`, or that count for `independent`); part K of N takes
//!   sets K, K + N, K + 2N, … until its budget, so parts never overlap whatever each one
//!   manages in its time. The budget stops a part within a pass (see [`crate::renderer`]), so
//!   its last set may be a prefix of whole passes: still unbiased, only less evenly stratified.

use std::fmt;
use std::ops::Range;

/// The sample indices a render takes (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Samples {
    /// The declared number of samples per pixel: stratified sets are built over it. `None` for
    /// an unbounded render (a time budget), whose sets have the scene's `sample_count`.
    pub total: Option<u32>,
    pub order: Order,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Order {
    /// The indices of one range, in passes (`u32::MAX` as the end: until the time budget).
    Range(Range<u32>),
    /// Sets `part`, `part + parts`, `part + 2·parts`, … until the time budget, which may end the
    /// last one after some of its passes.
    Sets { part: u32, parts: u32 },
}

impl Samples {
    /// The ordinary render: samples 0..spp of spp.
    pub fn first(spp: u32) -> Self {
        Samples {
            total: Some(spp),
            order: Order::Range(0..spp),
        }
    }

    /// An unbounded render (a time budget) on one machine: samples 0, 1, 2, … in passes.
    pub fn unbounded() -> Self {
        Samples {
            total: None,
            order: Order::Range(0..u32::MAX),
        }
    }

    /// Samples `range` of `total`.
    pub fn range(range: Range<u32>, total: u32) -> Result<Self, String> {
        if range.start >= range.end {
            return Err(format!(
                "the sample range {}..{} is empty: give A..B with A < B",
                range.start, range.end
            ));
        }
        if range.end > total {
            return Err(format!(
                "the sample range {}..{} goes past the {total} samples of the render (--spp)",
                range.start, range.end
            ));
        }
        Ok(Samples {
            total: Some(total),
            order: Order::Range(range),
        })
    }

    /// Part `part` of `parts` (0-based) of `total` samples, or of an unbounded render.
    pub fn part(part: u32, parts: u32, total: Option<u32>) -> Result<Self, String> {
        if parts == 0 || part >= parts {
            return Err(format!(
                "part {part}/{parts} does not exist: parts are numbered 0 to N-1 (e.g. 0/4 … 3/4)"
            ));
        }
        match total {
            None => Ok(Samples {
                total: None,
                order: Order::Sets { part, parts },
            }),
            Some(t) => {
                let r = part_range(part, parts, t);
                if r.is_empty() {
                    return Err(format!(
                        "part {part}/{parts} of {t} samples per pixel has no samples: use at most {t} parts"
                    ));
                }
                Ok(Samples {
                    total: Some(t),
                    order: Order::Range(r),
                })
            }
        }
    }

    /// How many samples the render takes, if bounded.
    pub fn count(&self) -> Option<u64> {
        match &self.order {
            Order::Range(r) if r.end != u32::MAX || self.total.is_some() => Some(r.len() as u64),
            _ => None,
        }
    }

    /// The ranges of indices to render, in order: one range, or the sets of `set` samples of a
    /// part of an unbounded render (ending before the indices leave 32 bits).
    pub fn chunks(&self, set: u32) -> Box<dyn Iterator<Item = Range<u32>> + '_> {
        match self.order {
            Order::Range(ref r) => Box::new(std::iter::once(r.clone())),
            Order::Sets { part, parts } => {
                let set = set.max(1) as u64;
                Box::new(
                    (0u64..)
                        .map(move |j| (part as u64 + j * parts as u64) * set)
                        .take_while(move |&start| start + set <= u32::MAX as u64)
                        .map(move |start| start as u32..(start + set) as u32),
                )
            }
        }
    }
}

/// The range of part `part` of `parts` of `total`: ⌊part·total/parts⌋..⌊(part+1)·total/parts⌋.
pub fn part_range(part: u32, parts: u32, total: u32) -> Range<u32> {
    let at = |k: u32| (k as u64 * total as u64 / parts as u64) as u32;
    at(part)..at(part + 1)
}

/// A set of sample indices as sorted, disjoint, non-adjacent ranges; written `0..16,32..48`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Ranges(Vec<Range<u32>>);

impl Ranges {
    pub fn new() -> Self {
        Ranges(Vec::new())
    }

    /// The indices of one range.
    pub fn of(r: Range<u32>) -> Self {
        let mut s = Ranges::new();
        s.add(r);
        s
    }

    /// Adds `r`; the ranges must not overlap the ones already held.
    pub fn add(&mut self, r: Range<u32>) {
        if r.is_empty() {
            return;
        }
        let at = self.0.partition_point(|q| q.start < r.start);
        debug_assert!(at == 0 || self.0[at - 1].end <= r.start);
        debug_assert!(at == self.0.len() || r.end <= self.0[at].start);
        self.0.insert(at, r);
        // Join neighbours that touch.
        let mut out: Vec<Range<u32>> = Vec::with_capacity(self.0.len());
        for q in self.0.drain(..) {
            match out.last_mut() {
                Some(last) if last.end == q.start => last.end = q.end,
                _ => out.push(q),
            }
        }
        self.0 = out;
    }

    pub fn ranges(&self) -> &[Range<u32>] {
        &self.0
    }

    /// The number of indices held.
    pub fn count(&self) -> u64 {
        self.0.iter().map(|r| r.len() as u64).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The first index held.
    pub fn first(&self) -> Option<u32> {
        self.0.first().map(|r| r.start)
    }

    /// The indices both hold.
    pub fn intersection(&self, other: &Ranges) -> Ranges {
        let mut out = Ranges::new();
        for a in &self.0 {
            for b in &other.0 {
                let (lo, hi) = (a.start.max(b.start), a.end.min(b.end));
                if lo < hi {
                    out.add(lo..hi);
                }
            }
        }
        out
    }

    /// The indices of 0..total not held.
    pub fn missing(&self, total: u32) -> Ranges {
        let mut out = Ranges::new();
        let mut at = 0;
        for r in &self.0 {
            if r.start > at {
                out.add(at..r.start.min(total));
            }
            at = at.max(r.end);
        }
        if at < total {
            out.add(at..total);
        }
        out
    }

    /// Parses `A..B[,C..D…]` (what [`fmt::Display`] writes).
    pub fn parse(s: &str) -> Result<Ranges, String> {
        let mut out = Ranges::new();
        let mut last_end = 0u32;
        for (i, item) in s.split(',').enumerate() {
            let (a, b) = item
                .trim()
                .split_once("..")
                .ok_or_else(|| format!("'{item}' is not a range A..B"))?;
            let a: u32 = a
                .trim()
                .parse()
                .map_err(|_| format!("'{item}' is not a range A..B of sample indices"))?;
            let b: u32 = b
                .trim()
                .parse()
                .map_err(|_| format!("'{item}' is not a range A..B of sample indices"))?;
            if a >= b || (i > 0 && a < last_end) {
                return Err(format!(
                    "'{s}' is not a sorted list of non-empty, disjoint ranges"
                ));
            }
            last_end = b;
            out.add(a..b);
        }
        Ok(out)
    }
}

impl fmt::Display for Ranges {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return write!(f, "none");
        }
        for (i, r) in self.0.iter().enumerate() {
            if i > 0 {
                write!(f, ",")?;
            }
            write!(f, "{}..{}", r.start, r.end)?;
        }
        Ok(())
    }
}

/// Parses `A..B`, a sample range of `luz render --samples`.
pub fn parse_range(s: &str) -> Result<Range<u32>, String> {
    let bad = || format!("'{s}' is not a sample range A..B (e.g. 0..64)");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let a: u32 = a.trim().parse().map_err(|_| bad())?;
    let b: u32 = b.trim().parse().map_err(|_| bad())?;
    if a >= b {
        return Err(format!(
            "the sample range {a}..{b} is empty: give A..B with A < B (e.g. 0..64)"
        ));
    }
    Ok(a..b)
}

/// Parses `K/N`, a part of `luz render --part`.
pub fn parse_part(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("'{s}' is not a part K/N (0-based: 0/4, 1/4, 2/4, 3/4)");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: u32 = k.trim().parse().map_err(|_| bad())?;
    let n: u32 = n.trim().parse().map_err(|_| bad())?;
    if n == 0 || k >= n {
        return Err(format!(
            "part {k}/{n} does not exist: parts are numbered 0 to N-1 (0/{n} … {}/{n})",
            n.max(1) - 1
        ));
    }
    Ok((k, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_of_a_total_tile_it_exactly() {
        for total in [1u32, 7, 64, 100, 1000] {
            for parts in 1..=total.min(9) {
                let mut all = Ranges::new();
                for k in 0..parts {
                    let s = Samples::part(k, parts, Some(total)).unwrap();
                    let Order::Range(r) = s.order else {
                        panic!("a bounded part is a range")
                    };
                    assert!(all.intersection(&Ranges(vec![r.clone()])).is_empty());
                    all.add(r);
                }
                assert_eq!(all, Ranges::of(0..total), "{parts} parts of {total}");
            }
        }
        assert!(Samples::part(0, 5, Some(4)).is_err(), "an empty part");
        assert!(Samples::part(3, 3, Some(9)).is_err());
    }

    #[test]
    fn unbounded_parts_take_interleaved_whole_sets() {
        let sets = |k| -> Vec<Range<u32>> {
            Samples::part(k, 3, None)
                .unwrap()
                .chunks(16)
                .take(3)
                .collect()
        };
        assert_eq!(sets(0), vec![0..16, 48..64, 96..112]);
        assert_eq!(sets(2), vec![32..48, 80..96, 128..144]);
        let last = Samples::part(0, 1, None).unwrap().chunks(1 << 30).last();
        assert_eq!(last, Some(1 << 31..3 << 30), "the indices stay in 32 bits");
    }

    #[test]
    fn ranges_join_count_and_find_the_missing() {
        let mut r = Ranges::new();
        r.add(32..48);
        r.add(0..16);
        r.add(16..20);
        assert_eq!(r.to_string(), "0..20,32..48");
        assert_eq!(r.count(), 36);
        assert_eq!(r.missing(64).to_string(), "20..32,48..64");
        assert_eq!(r.missing(40).to_string(), "20..32");
        assert_eq!(Ranges::parse("0..20,32..48").unwrap(), r);
        let other = Ranges::parse("10..40").unwrap();
        assert_eq!(r.intersection(&other).to_string(), "10..20,32..40");
        assert!(Ranges::parse("5..3").is_err());
        assert!(Ranges::parse("0..8,4..12").is_err());
        assert!(Ranges::parse("0-8").is_err());
        assert_eq!(Ranges::new().to_string(), "none");
    }

    #[test]
    fn part_and_range_syntax() {
        assert_eq!(parse_part("2/4"), Ok((2, 4)));
        assert!(parse_part("4/4").unwrap_err().contains("0 to N-1"));
        assert!(parse_part("1-4").is_err());
        assert_eq!(parse_range("16..48"), Ok(16..48));
        assert!(parse_range("16-48").is_err());
        assert!(parse_range("8..4").unwrap_err().contains("empty"));
        assert!(parse_range("8..8").unwrap_err().contains("empty"));
        let (a, b) = (8, 4);
        assert!(Samples::range(a..b, 16).is_err());
        assert!(Samples::range(8..32, 16).unwrap_err().contains("past"));
    }
}
