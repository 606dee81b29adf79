//! The kernel operators behind `LaplaceOperator`: application, diagonal, CSR, dense form.

use super::*;

impl LaplaceOperator for KernelOperator {
    fn name(&self) -> &str {
        &self.name
    }

    fn parameters(&self) -> String {
        let t = self.data.t;
        if let Some(bound) = self.approximation {
            return format!(
                "t={t},evaluation={},approximation={bound:.1e}",
                self.plan.describe()
            );
        }
        match self.evaluation {
            KernelEvaluation::Exact => format!("t={t},evaluation=exact"),
            KernelEvaluation::Truncated { tolerance } => {
                format!("t={t},evaluation=truncated,tolerance={tolerance}")
            }
            KernelEvaluation::Fast { tolerance } | KernelEvaluation::Gridded { tolerance } => {
                if self.plan.is_transform() {
                    format!(
                        "t={t},evaluation={},tolerance={tolerance}",
                        self.plan.describe()
                    )
                } else {
                    format!("t={t},evaluation=fast(direct),tolerance={tolerance}")
                }
            }
        }
    }

    fn len(&self) -> usize {
        self.data.len()
    }

    fn apply(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        check_apply(self.len(), u, out)?;
        let data = &*self.data;
        let bound = self.plan.laplacian(data, u, out);
        crate::context::check()?;
        let Some(tolerance) = self.checked_tolerance() else {
            return Ok(());
        };
        let accept = |bound: f64, out: &[f64]| meets_tolerance(bound, out, tolerance);
        if accept(bound, out) {
            return Ok(());
        }
        // Rare (a near-zero Lu): tighten a grid twice, then sum directly.
        if let Some(mut delta) = self.plan.grid_delta() {
            let gridded_only = matches!(self.evaluation, KernelEvaluation::Gridded { .. });
            for _ in 0..2 {
                delta = (delta * 1e-3).max(1e-15);
                if let Some(tight) = planner::plan_transform(data, gridded_only, delta)? {
                    let bound = tight.laplacian(data, u, out);
                    if accept(bound, out) {
                        return Ok(());
                    }
                }
            }
        }
        AllPairs.laplacian(data, u, out);
        Ok(())
    }

    /// The lattice passes share their work across the block (the other strategies go vector by
    /// vector); a vector whose result misses the tolerance (rare: a near-zero `Lu`) is redone by
    /// [`apply`](Self::apply), which tightens or falls back to direct sums.
    fn apply_block(&self, u: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.len();
        crate::operators::check_block(n, u, out)?;
        if u.is_empty() {
            return Ok(());
        }
        let count = u.len() / n;
        let data = &*self.data;
        let bounds = self.plan.laplacian_block(data, u, out, count);
        crate::context::check()?;
        let Some(tolerance) = self.checked_tolerance() else {
            return Ok(());
        };
        for ((u, out), bound) in u.chunks_exact(n).zip(out.chunks_exact_mut(n)).zip(bounds) {
            if !meets_tolerance(bound, out, tolerance) {
                self.apply(u, out)?;
            }
        }
        Ok(())
    }

    fn diagonal(&self) -> Vec<f64> {
        self.plan.diagonal(&self.data)
    }

    fn heat_kernel(&self) -> Option<&KernelOperator> {
        (self.name == "heat").then_some(self)
    }

    /// The separable lattice passes with a larger factor cut, verified against this
    /// operator's (see the lattice strategy's `relaxed_plan`): on bunny-128 at t = 3 voxel²
    /// and accuracy 1e-11, reach 42 → 35 lattice steps (bound 2.9e-12). Other strategies have none.
    fn approximation(&self, accuracy: f64) -> Result<Option<Box<dyn LaplaceOperator>>> {
        let accuracy = ensure_positive("approximation accuracy", accuracy)?;
        if self.approximation.is_some() || !self.plan.is_transform() {
            return Ok(None);
        }
        let relaxed = self.plan.relaxed(&self.data, accuracy);
        crate::context::check()?;
        Ok(relaxed.map(|(plan, bound)| {
            Box::new(KernelOperator {
                name: self.name.clone(),
                evaluation: self.evaluation,
                data: Arc::clone(&self.data),
                plan: Arc::from(plan),
                approximation: Some(bound),
            }) as Box<dyn LaplaceOperator>
        }))
    }

    fn weights(&self) -> &[f64] {
        &self.data.weights
    }

    /// Direct fill, no CSR: `S_ij = −c·K_ij·√(w_i w_j)` (exactly symmetric), `S_ii` = the kept
    /// off-diagonal row sum `c·Σ_j K_ij w_j`. Two parallel passes over the pairs.
    fn symmetric_dense_lower(&self, drop_tolerance: f64) -> Result<Vec<f64>> {
        let drop = crate::error::ensure_finite("drop tolerance", drop_tolerance)?.max(0.0);
        let data = &*self.data;
        let n = self.len();
        let sqrt_w = crate::operators::positive_sqrt_weights(&data.weights)?;
        let kept = |i: usize, j: usize| {
            let k = data.kernel(i, j);
            if k >= drop {
                k
            } else {
                0.0
            }
        };
        let diagonal: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                let s: f64 = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| kept(i, j) * data.weights[j])
                    .sum();
                data.c * s
            })
            .collect();
        let mut s = crate::context::try_zeroed_f64(n * n)?;
        if n == 0 {
            return Ok(s);
        }
        s.par_chunks_mut(n).enumerate().for_each(|(c, column)| {
            column[c] = diagonal[c];
            for (r, o) in column.iter_mut().enumerate().skip(c + 1) {
                *o = -data.c * kept(r, c) * sqrt_w[r] * sqrt_w[c];
            }
        });
        Ok(s)
    }

    /// The pairs within the drop tolerance's radius `√(−4t·ln drop)` of each point, found by a
    /// cell index (`O(N·neighbours)`); all pairs when nothing is dropped or the radius covers
    /// the points (`O(N²)`). Each kept kernel entry is evaluated once. Rows are built in
    /// parallel; a shared count stops every row as soon as the total would pass the limit.
    fn to_csr(&self, drop_tolerance: f64) -> Result<CsrMatrix> {
        self.truncated_csr(drop_tolerance, true)
    }
}

impl KernelOperator {
    /// [`LaplaceOperator::to_csr`], with the cell index (`cells`) or over all pairs (the
    /// reference it must equal bit for bit).
    pub(super) fn truncated_csr(&self, drop_tolerance: f64, cells: bool) -> Result<CsrMatrix> {
        let drop = crate::error::ensure_finite("drop tolerance", drop_tolerance)?.max(0.0);
        let data = &*self.data;
        let n = self.len();
        let total = AtomicUsize::new(0);
        // Entries (a column and a value, 12 bytes) the context's memory budget allows.
        let limit = match crate::context::memory_budget() {
            0 => MAX_NNZ,
            bytes => MAX_NNZ.min((bytes / 12).min(usize::MAX as u64) as usize),
        };
        // K ≥ drop ⇔ d ≤ √(−4t ln drop); a relative margin covers rounding in K.
        let index = (cells && drop > 0.0)
            .then(|| (-4.0 * data.t * drop.ln()).max(0.0).sqrt() * (1.0 + 1e-9))
            .filter(|&r| r < data.diameter)
            .map(|r| cells::CellIndex::neighbours(&data.points(), r.max(f64::MIN_POSITIVE)));
        let progress = crate::context::Counter::new(n);
        let rows: Option<Vec<(Vec<u32>, Vec<f64>)>> = (0..n)
            .into_par_iter()
            .map(|i| {
                if total.load(Ordering::Relaxed) > limit || !progress.add(1) {
                    return None;
                }
                let mut cols = Vec::new();
                let mut vals = Vec::new();
                let mut kept_sum = 0.0;
                let mut diagonal = 0;
                let mut consider = |j: usize| {
                    if j == i {
                        diagonal = cols.len();
                        cols.push(j as u32);
                        vals.push(0.0);
                        return;
                    }
                    let k = data.kernel(i, j);
                    if k >= drop {
                        let v = data.c * k * data.weights[j];
                        cols.push(j as u32);
                        vals.push(v);
                        kept_sum += v;
                    }
                };
                match &index {
                    Some(index) => {
                        let mut candidates = Vec::new();
                        index.for_each_neighbour(i, |j| candidates.push(j as u32));
                        // Ascending columns: the same entries and sums as over all pairs.
                        candidates.sort_unstable();
                        candidates.into_iter().for_each(|j| consider(j as usize));
                    }
                    None => (0..n).for_each(&mut consider),
                }
                // The diagonal balances the kept entries: rows sum to zero.
                vals[diagonal] = -kept_sum;
                let before = total.fetch_add(cols.len(), Ordering::Relaxed);
                (before + cols.len() <= limit).then_some((cols, vals))
            })
            .collect();
        crate::context::check()?;
        let Some(rows) = rows else {
            return Err(Error::TooLarge(format!(
                "more than {limit} entries at drop tolerance {drop_tolerance} (the limit, or the \
                 context's memory budget at 12 bytes per entry); raise the tolerance"
            )));
        };
        let kept = rows.iter().map(|(c, _)| c.len()).sum();
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let mut cols = Vec::with_capacity(kept);
        let mut vals = Vec::with_capacity(kept);
        for (c, v) in rows {
            cols.extend(c);
            vals.extend(v);
            row_ptr.push(cols.len());
        }
        Ok(CsrMatrix {
            n,
            row_ptr,
            cols,
            vals,
        })
    }
}
