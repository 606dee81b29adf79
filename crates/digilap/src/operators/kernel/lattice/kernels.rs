//! The multiply-add kernels of the passes (fixed-width groups the compiler vectorises).

/// `acc[j] += Σ f·data[e·b + j]` over the terms `(f, e)` of `terms()`, in their order, for
/// each of the `b = acc.len()` interleaved vectors. The vectors go by groups of 8, 4, then 1
/// held in registers across the terms (the terms are walked once per group): accumulating in
/// memory would chain every multiply-add through a store and a load.
#[inline(always)]
pub(super) fn multiply_add_block<I: Iterator<Item = (f64, usize)>>(
    acc: &mut [f64],
    data: &[f64],
    terms: impl Fn() -> I,
) {
    let b = acc.len();
    let mut j = 0;
    while j + 8 <= b {
        multiply_add_group::<8, I>(acc, j, b, data, terms());
        j += 8;
    }
    while j + 4 <= b {
        multiply_add_group::<4, I>(acc, j, b, data, terms());
        j += 4;
    }
    while j + 2 <= b {
        multiply_add_group::<2, I>(acc, j, b, data, terms());
        j += 2;
    }
    while j < b {
        multiply_add_group::<1, I>(acc, j, b, data, terms());
        j += 1;
    }
}

/// [`multiply_add_rows`] with the factors given by an iterator: gathered into `buffer` once
/// when the vectors go in several groups, summed straight from the iterator for a single
/// vector (the same terms in the same order either way).
#[inline(always)]
pub(super) fn multiply_add_terms(
    acc: &mut [f64],
    rows: &[f64],
    factors: impl Iterator<Item = f64>,
    buffer: &mut Vec<f64>,
) {
    if let [single] = acc {
        let (mut even, mut odd) = (*single, -0.0f64);
        let mut terms = factors.zip(rows);
        while let Some((f, v)) = terms.next() {
            even += f * v;
            let Some((f, v)) = terms.next() else { break };
            odd += f * v;
        }
        *single = even + odd;
        return;
    }
    buffer.clear();
    buffer.extend(factors);
    multiply_add_rows(acc, rows, buffer);
}

/// `acc[j] += Σ_k factors[k]·rows[k·b + j]` for each of the `b = acc.len()` interleaved
/// vectors, the terms in order and split by parity as [`multiply_add_group`] does: what
/// [`multiply_add_block`] computes for consecutive rows, with the factors gathered once for
/// all the groups of vectors and the rows read as one contiguous stream.
#[inline(always)]
pub(super) fn multiply_add_rows(acc: &mut [f64], rows: &[f64], factors: &[f64]) {
    let b = acc.len();
    debug_assert_eq!(rows.len(), factors.len() * b);
    let mut j = 0;
    while j + 8 <= b {
        multiply_add_rows_group::<8>(acc, j, rows, factors);
        j += 8;
    }
    while j + 4 <= b {
        multiply_add_rows_group::<4>(acc, j, rows, factors);
        j += 4;
    }
    while j + 2 <= b {
        multiply_add_rows_group::<2>(acc, j, rows, factors);
        j += 2;
    }
    while j < b {
        multiply_add_rows_group::<1>(acc, j, rows, factors);
        j += 1;
    }
}

/// [`multiply_add_rows`] for the vectors `j..j + W`.
#[inline(always)]
pub(super) fn multiply_add_rows_group<const W: usize>(
    acc: &mut [f64],
    j: usize,
    rows: &[f64],
    factors: &[f64],
) {
    let b = acc.len();
    let mut even = [0.0f64; W];
    even.copy_from_slice(&acc[j..j + W]);
    let mut odd = [-0.0f64; W];
    let pairs = factors.len() / 2;
    for (f, v) in factors
        .chunks_exact(2)
        .zip(rows.chunks_exact(2 * b))
        .take(pairs)
    {
        let (v0, v1) = (&v[j..j + W], &v[b + j..b + j + W]);
        for l in 0..W {
            even[l] += f[0] * v0[l];
        }
        for l in 0..W {
            odd[l] += f[1] * v1[l];
        }
    }
    if factors.len() % 2 == 1 {
        let f = factors[factors.len() - 1];
        let v = &rows[(factors.len() - 1) * b + j..][..W];
        for l in 0..W {
            even[l] += f * v[l];
        }
    }
    for l in 0..W {
        acc[j + l] = even[l] + odd[l];
    }
}

/// [`multiply_add_block`] for the vectors `j..j + W`. Each vector's sum is split by parity
/// into two, `(acc + t₀ + t₂ + …) + (−0.0 + t₁ + t₃ + …)`: two independent chains of
/// additions, so that a sum waits half as long on the latency of each addition (a sum of ~40
/// terms is latency-bound). −0.0 is the additive identity: sums of one term, and signed zeros,
/// come out as recursive summation's, and the rounding bound is that of recursive summation
/// over the same length. The split depends on the terms only, not on the group width, so a
/// vector's sum is the same bits in any block.
#[inline(always)]
pub(super) fn multiply_add_group<const W: usize, I: Iterator<Item = (f64, usize)>>(
    acc: &mut [f64],
    j: usize,
    b: usize,
    data: &[f64],
    mut terms: I,
) {
    let mut even = [0.0f64; W];
    even.copy_from_slice(&acc[j..j + W]);
    let mut odd = [-0.0f64; W];
    #[inline(always)]
    fn add<const W: usize>(r: &mut [f64; W], f: f64, v: &[f64]) {
        let v = &v[..W];
        for l in 0..W {
            r[l] += f * v[l];
        }
    }
    while let Some((f, e)) = terms.next() {
        add(&mut even, f, &data[e * b + j..]);
        let Some((f, e)) = terms.next() else { break };
        add(&mut odd, f, &data[e * b + j..]);
    }
    for l in 0..W {
        acc[j + l] = even[l] + odd[l];
    }
}
