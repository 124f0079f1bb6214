//! The stored orders of [`super::LnLikelihood`] regrouped for its fast path: orders of one shape
//! (items, factors) side by side in blocks of [`LANES`], so that every step of the Plackett–Luce
//! product (rewards, shift by the maximum, exponential, suffix sums) handles a whole block per
//! instruction. Each order's arithmetic is the same operations in the same order as one order
//! at a time, so the probabilities are bit-for-bit the same.

use super::plackett_luce::FAST_PATH_MIN_LOG;

/// Orders per block.
pub(super) const LANES: usize = 8;

/// Every stored order, grouped by shape.
#[derive(Debug, Clone, Default)]
pub(super) struct OrderBlocks {
    d: usize,
    groups: Vec<Group>,
}

/// The orders of one shape.
#[derive(Debug, Clone)]
struct Group {
    items: usize,
    factors: usize,
    /// Feature f of the item at position `pos` of lane `lane` of block `b`, at
    /// `x[((b * items + pos) * d + f) * LANES + lane]`; unused lanes hold zeros.
    x: Vec<f64>,
    /// The order (span) index of each lane in use, block by block.
    spans: Vec<usize>,
}

impl OrderBlocks {
    pub(super) fn new(d: usize) -> Self {
        OrderBlocks {
            d,
            groups: Vec::new(),
        }
    }

    /// Adds order `span`: the feature rows of its items, best first, and its number of factors.
    pub(super) fn push<'r>(
        &mut self,
        span: usize,
        rows: impl ExactSizeIterator<Item = &'r [f64]>,
        factors: usize,
    ) {
        let items = rows.len();
        let d = self.d;
        let group = match self
            .groups
            .iter_mut()
            .position(|g| g.items == items && g.factors == factors)
        {
            Some(g) => &mut self.groups[g],
            None => {
                self.groups.push(Group {
                    items,
                    factors,
                    x: Vec::new(),
                    spans: Vec::new(),
                });
                self.groups.last_mut().expect("just pushed")
            }
        };
        let (block, lane) = (group.spans.len() / LANES, group.spans.len() % LANES);
        if lane == 0 {
            group.x.resize((block + 1) * items * d * LANES, 0.0);
        }
        for (pos, row) in rows.enumerate() {
            for (f, &x) in row.iter().enumerate() {
                group.x[((block * items + pos) * d + f) * LANES + lane] = x;
            }
        }
        group.spans.push(span);
    }
}

/// The Plackett–Luce probability of every stored order under each of several reward vectors:
/// the body of [`super::LnLikelihood`]'s `span_probabilities`, inlined into its vector copies
/// ([`crate::simd::fast`]). Each step runs over every mode and block of a shape before the
/// next, so that their chains overlap instead of waiting on each other's latency.
pub(super) struct SpanProbabilities<'a, S> {
    /// The level the kernel runs at ([`crate::simd::at`]'s), for the helpers with copies of
    /// their own: the rewards and the exponential.
    pub level: crate::simd::Level,
    pub blocks: &'a OrderBlocks,
    /// How many reward vectors `omegas` holds.
    pub modes: usize,
    /// The modes' reward vectors one after another, `d` values each.
    pub omegas: &'a [f64],
    /// Grown as needed, and kept for the next call.
    pub scratch: &'a mut Vec<f64>,
    /// Set for the orders whose shifted weights could underflow under any of the modes.
    pub exact: &'a mut [bool],
    /// Receives (order, mode, probability) of every order and mode; each order's modes come
    /// in increasing order (a caller may sum them as they arrive).
    pub store: S,
}

impl<S: FnMut(usize, usize, f64)> crate::simd::Kernel for SpanProbabilities<'_, S> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let SpanProbabilities {
            level,
            blocks,
            modes,
            omegas,
            scratch,
            exact,
            mut store,
        } = self;
        let d = blocks.d;
        for group in &blocks.groups {
            let (k, factors) = (group.items, group.factors);
            let n_blocks = group.spans.len().div_ceil(LANES);
            // The values of mode m and block b: k positions of LANES lanes, at (m, b)'s index.
            let per = k * LANES;
            let len = modes * n_blocks * per;
            if scratch.len() < len {
                scratch.resize(len, 0.0);
            }
            let all = &mut scratch[..len];
            let index = |m: usize, b: usize| (m * n_blocks + b) * per;
            let lanes_of =
                |b: usize| &group.spans[b * LANES..group.spans.len().min((b + 1) * LANES)];
            // Rewards, each 0 + x_0·ω_0 + x_1·ω_1 + … in feature order, shifted by the
            // maximum so that the weights lie in (0, 1].
            for m in 0..modes {
                let omega = &omegas[m * d..(m + 1) * d];
                for b in 0..n_blocks {
                    let e = &mut all[index(m, b)..][..per];
                    let x = &group.x[b * k * d * LANES..][..k * d * LANES];
                    let lowest = crate::simd::shifted_rewards_at(level, x, omega, e)
                        .unwrap_or_else(|| shifted_rewards(x, omega, e));
                    for (&span, low) in lanes_of(b).iter().zip(lowest) {
                        // A NaN reward leaves `lowest` as it was (the minimum skips it); its
                        // probability comes out NaN, which the caller sends to the exact path.
                        let above = low.partial_cmp(&FAST_PATH_MIN_LOG);
                        if above != Some(std::cmp::Ordering::Greater) {
                            exact[span] = true;
                        }
                    }
                }
            }
            crate::simd::exp_nonpositive_in_place_at(level, all);
            // Π_i e_i / Π_i S_i, the suffix sums S_i built from the unranked end.
            for m in 0..modes {
                for b in 0..n_blocks {
                    let e = &all[index(m, b)..][..per];
                    let mut suffix = [0.0f64; LANES];
                    for r in e[factors * LANES..].chunks_exact(LANES) {
                        for l in 0..LANES {
                            suffix[l] += r[l];
                        }
                    }
                    let (mut num, mut den) = ([1.0f64; LANES], [1.0f64; LANES]);
                    for r in e[..factors * LANES].chunks_exact(LANES).rev() {
                        for l in 0..LANES {
                            suffix[l] += r[l];
                            num[l] *= r[l];
                            den[l] *= suffix[l];
                        }
                    }
                    for (l, &span) in lanes_of(b).iter().enumerate() {
                        store(span, m, num[l] / den[l]);
                    }
                }
            }
        }
    }
}

/// The rewards of one block, shifted by their maximum, into `e`; the lowest shifted value of
/// each order (what [`crate::simd::shifted_rewards_at`] does with its own copies).
#[inline(always)]
fn shifted_rewards(x: &[f64], omega: &[f64], e: &mut [f64]) -> [f64; LANES] {
    let d = omega.len();
    for (x, r) in x.chunks_exact(d * LANES).zip(e.chunks_exact_mut(LANES)) {
        let mut acc = [0.0f64; LANES];
        for (x, &w) in x.chunks_exact(LANES).zip(omega) {
            for l in 0..LANES {
                acc[l] += x[l] * w;
            }
        }
        r.copy_from_slice(&acc);
    }
    let mut mx = [f64::NEG_INFINITY; LANES];
    for r in e.chunks_exact(LANES) {
        for l in 0..LANES {
            mx[l] = mx[l].max(r[l]);
        }
    }
    let mut lowest = [0.0f64; LANES];
    for r in e.chunks_exact_mut(LANES) {
        for l in 0..LANES {
            r[l] -= mx[l];
            lowest[l] = lowest[l].min(r[l]);
        }
    }
    lowest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Level;
    use rand::Rng;

    /// (order, probability bits) of every order, and the exact-path flags.
    fn probabilities(
        blocks: &OrderBlocks,
        omega: &[f64],
        spans: usize,
        level: crate::simd::Level,
    ) -> Vec<u64> {
        let mut scratch = Vec::new();
        let mut exact = vec![false; spans];
        let modes = omega.len() / blocks.d;
        let mut out = vec![0u64; spans * modes];
        let kernel = SpanProbabilities {
            level,
            blocks,
            modes,
            omegas: omega,
            scratch: &mut scratch,
            exact: &mut exact,
            store: |t: usize, m: usize, p: f64| out[t * modes + m] = p.to_bits(),
        };
        crate::simd::at(level, kernel);
        out.extend(exact.iter().map(|&e| e as u64));
        out
    }

    #[test]
    fn the_vector_copies_give_the_same_bits_as_the_baseline() {
        // Feature counts with a copy of their own at AVX-512 and one without.
        for d in [5, 8, 17] {
            vector_copies_match_at(d);
        }
    }

    fn vector_copies_match_at(d: usize) {
        let mut rng = crate::rng::seeded(11);
        let mut blocks = OrderBlocks::new(d);
        // Three shapes, none filling its last block; at the largest scale some rewards reach
        // the exact path.
        let shapes = [(6, 5), (6, 3), (9, 8)];
        let mut spans = 0;
        for t in 0..29 {
            let (items, factors) = shapes[t % 3];
            let rows: Vec<Vec<f64>> = (0..items)
                .map(|_| (0..d).map(|_| rng.gen_range(-4.0..4.0)).collect())
                .collect();
            blocks.push(spans, rows.iter().map(Vec::as_slice), factors);
            spans += 1;
        }
        for (scale, modes) in [(0.1, 1), (1.0, 2), (100.0, 3)] {
            let omega: Vec<f64> = (0..modes * d)
                .map(|_| scale * rng.gen_range(-1.0..1.0))
                .collect();
            // Called from here, the kernel at the baseline is compiled for the build's target.
            let baseline = probabilities(&blocks, &omega, spans, Level::Baseline);
            // The exact-path flags follow the probabilities: none at the smallest scale, some
            // at the largest, so the comparison covers them both ways.
            let flagged = baseline[spans * modes..].contains(&1);
            assert_eq!(flagged, scale > 10.0, "d = {d}, scale {scale}");
            for level in Level::available() {
                let fast = probabilities(&blocks, &omega, spans, level);
                assert_eq!(fast, baseline, "{level:?}, d = {d}, scale {scale}");
            }
        }
        if Level::available().len() < 3 {
            eprintln!(
                "only {:?} here: the wider copies were not compared",
                Level::available()
            );
        }
    }
}
