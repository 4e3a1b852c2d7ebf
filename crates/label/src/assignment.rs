//! Optimal matching of markers to points with a "no label" option.
//!
//! Each row (a marker's prediction) either takes one column (an observed point) at its cost, or stays
//! unassigned at its *gate* cost. Columns left over cost nothing: they are ghosts or markers we do not know.
//! Minimising the total gives the optimal gated assignment, in which no name is given twice and a pair is only
//! ever used when its cost is below the row's gate.
//!
//! The problem is solved exactly with the shortest-augmenting-path method (Crouse 2016, the algorithm of
//! SciPy's `linear_sum_assignment`) from the `lsap` crate, on a rectangular matrix `rows × (cols + rows)`
//! whose extra columns are the rows' private "no label" options. Before that, the rows and columns are split into
//! the connected components of the gated graph: in tracking almost every component is a single pair, which is
//! assigned without building any matrix, so the cubic solver only sees the few contested groups. Callers that
//! know their few allowed pairs hand over just those ([`Assigner::assign_pairs`]) instead of a mostly forbidden
//! matrix.
//!
//! ```
//! use swarmlabel_label::assignment::assign_gated;
//! // Two markers, three points; marker 1 is far from everything (occluded), point 2 is a ghost.
//! let cost = [1.0, 5.0, 9.0,
//!             50.0, 60.0, 70.0];
//! let gate = [10.0, 10.0];
//! assert_eq!(assign_gated(2, 3, &cost, &gate), vec![Some(0), None]);
//! ```

/// Finite stand-in for a forbidden pair; `lsap` rejects infinities.
const FORBIDDEN: f64 = 1e15;

/// Reusable buffers for [`assign_gated`]-style calls in a hot loop.
#[derive(Debug, Default, Clone)]
pub struct Assigner {
    parent: Vec<usize>,
    comp_rows: Vec<Vec<usize>>,
    comp_cols: Vec<Vec<usize>>,
    /// Per contested component, the indices into the pair list of its pairs.
    comp_pairs: Vec<Vec<usize>>,
    root_to_comp: Vec<usize>,
    /// Each row's and column's index within its component.
    local: Vec<usize>,
    matrix: Vec<f64>,
    allowed: Vec<bool>,
    row_deg: Vec<u32>,
    col_deg: Vec<u32>,
    pairs: Vec<(usize, usize, f64)>,
}

/// The optimal gated assignment of `rows` to `cols` (see the module docs). `cost` is row-major `rows × cols`;
/// non-finite or negative-infinite-free values above the row's gate mean "never". Returns, for each row, its column.
pub fn assign_gated(rows: usize, cols: usize, cost: &[f64], gate: &[f64]) -> Vec<Option<usize>> {
    Assigner::default().assign(rows, cols, cost, gate)
}

impl Assigner {
    pub fn new() -> Self {
        Self::default()
    }

    /// As [`assign_gated`], reusing this assigner's buffers.
    pub fn assign(
        &mut self,
        rows: usize,
        cols: usize,
        cost: &[f64],
        gate: &[f64],
    ) -> Vec<Option<usize>> {
        if rows == 0 || cols == 0 || cost.len() < rows * cols || gate.len() < rows {
            return vec![None; rows];
        }
        let mut pairs = std::mem::take(&mut self.pairs);
        pairs.clear();
        for i in 0..rows {
            for j in 0..cols {
                let c = cost[i * cols + j];
                if c.is_finite() && c < gate[i] {
                    pairs.push((i, j, c));
                }
            }
        }
        let out = self.assign_pairs(rows, cols, &pairs, gate);
        self.pairs = pairs;
        out
    }

    /// As [`Assigner::assign`], given only the allowed pairs as (row, column, cost), in row-major order, each
    /// with a finite cost under its row's gate; every other pair is forbidden. For callers that know their few
    /// allowed pairs (tracking: a marker's prediction has one or two points within its gate), this skips building
    /// and scanning the mostly forbidden `rows × cols` matrix; the answer is the one the matrix would give.
    pub fn assign_pairs(
        &mut self,
        rows: usize,
        cols: usize,
        pairs: &[(usize, usize, f64)],
        gate: &[f64],
    ) -> Vec<Option<usize>> {
        let mut out = Vec::new();
        self.assign_pairs_into(rows, cols, pairs, gate, &mut out);
        out
    }

    /// As [`Assigner::assign_pairs`], into `out` (cleared first, then one entry per row), for a caller that
    /// solves once a frame and keeps the answer's buffer.
    #[allow(clippy::needless_range_loop)] // rows and columns index several arrays at once
    pub fn assign_pairs_into(
        &mut self,
        rows: usize,
        cols: usize,
        pairs: &[(usize, usize, f64)],
        gate: &[f64],
        out: &mut Vec<Option<usize>>,
    ) {
        out.clear();
        out.resize(rows, None);
        if rows == 0 || cols == 0 || gate.len() < rows {
            return;
        }
        self.row_deg.clear();
        self.row_deg.resize(rows, 0);
        self.col_deg.clear();
        self.col_deg.resize(cols, 0);
        // Each row's only candidate while it has one, built in `out` itself (the common answer, below).
        for &(i, j, _) in pairs {
            self.row_deg[i] += 1;
            self.col_deg[j] += 1;
            out[i] = Some(j);
        }
        let mut degree_one = true;
        for i in 0..rows {
            if self.row_deg[i] > 1 {
                degree_one = false;
                out[i] = None;
            }
        }
        // Fast path: a row whose single candidate has no other candidate row is trivially matched.
        if degree_one && self.col_deg.iter().all(|&d| d <= 1) {
            return;
        }
        out.iter_mut().for_each(|o| *o = None);
        // Union-find over rows (0..rows) and columns (rows..rows+cols), only when the fast path does not answer.
        let n = rows + cols;
        self.parent.clear();
        self.parent.extend(0..n);
        for &(i, j, _) in pairs {
            union(&mut self.parent, i, rows + j);
        }
        self.root_to_comp.clear();
        self.root_to_comp.resize(n, usize::MAX);
        let mut ncomp = 0;
        for v in 0..n {
            let r = find(&mut self.parent, v);
            if self.root_to_comp[r] == usize::MAX {
                self.root_to_comp[r] = ncomp;
                ncomp += 1;
            }
        }
        for c in self
            .comp_rows
            .iter_mut()
            .chain(self.comp_cols.iter_mut())
            .chain(self.comp_pairs.iter_mut())
        {
            c.clear();
        }
        if self.comp_rows.len() < ncomp {
            self.comp_rows.resize(ncomp, Vec::new());
            self.comp_cols.resize(ncomp, Vec::new());
            self.comp_pairs.resize(ncomp, Vec::new());
        }
        self.local.clear();
        self.local.resize(n, 0);
        for i in 0..rows {
            let c = self.root_to_comp[find(&mut self.parent, i)];
            self.local[i] = self.comp_rows[c].len();
            self.comp_rows[c].push(i);
        }
        for j in 0..cols {
            let c = self.root_to_comp[find(&mut self.parent, rows + j)];
            self.local[rows + j] = self.comp_cols[c].len();
            self.comp_cols[c].push(j);
        }
        for (e, &(i, _, _)) in pairs.iter().enumerate() {
            let c = self.root_to_comp[find(&mut self.parent, i)];
            self.comp_pairs[c].push(e);
        }
        for c in 0..ncomp {
            let (cr, cc) = (&self.comp_rows[c], &self.comp_cols[c]);
            if cr.is_empty() || cc.is_empty() {
                continue;
            }
            if cr.len() == 1 && cc.len() == 1 {
                out[cr[0]] = Some(cc[0]);
                continue;
            }
            let (r, k) = (cr.len(), cc.len());
            let w = k + r;
            self.matrix.clear();
            self.matrix.resize(r * w, FORBIDDEN);
            self.allowed.clear();
            self.allowed.resize(r * k, false);
            for &e in &self.comp_pairs[c] {
                let (i, j, cost) = pairs[e];
                let (a, b) = (self.local[i], self.local[rows + j]);
                self.matrix[a * w + b] = cost;
                self.allowed[a * k + b] = true;
            }
            for (a, &i) in cr.iter().enumerate() {
                self.matrix[a * w + k + a] = gate[i].min(FORBIDDEN / 2.0);
            }
            match lsap::solve(r, w, &self.matrix, false) {
                Ok((rs, cs)) => {
                    for (a, b) in rs.into_iter().zip(cs) {
                        if b < k && self.allowed[a * k + b] {
                            out[cr[a]] = Some(cc[b]);
                        }
                    }
                }
                Err(_) => {
                    // Only reachable with NaN costs (filtered out of the pairs): fall back to greedy so a frame
                    // is never lost to a numerical oddity.
                    let mine = self.comp_pairs[c].iter().map(|&e| pairs[e]);
                    greedy(mine, cols, out);
                }
            }
        }
    }
}

/// Cheapest pair first, among `pairs` (allowed ones, row-major; ties keep that order).
fn greedy(
    pairs: impl Iterator<Item = (usize, usize, f64)>,
    cols: usize,
    out: &mut [Option<usize>],
) {
    let mut pairs: Vec<(f64, usize, usize)> = pairs.map(|(i, j, c)| (c, i, j)).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut used_c = vec![false; cols];
    for (_, i, j) in pairs {
        if out[i].is_none() && !used_c[j] {
            out[i] = Some(j);
            used_c[j] = true;
        }
    }
}

fn find(parent: &mut [usize], mut v: usize) -> usize {
    while parent[v] != v {
        parent[v] = parent[parent[v]];
        v = parent[v];
    }
    v
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra] = rb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn total(rows: usize, cols: usize, cost: &[f64], gate: &[f64], a: &[Option<usize>]) -> f64 {
        (0..rows)
            .map(|i| a[i].map_or(gate[i], |j| cost[i * cols + j]))
            .sum()
    }

    /// Exhaustive optimum for tiny problems.
    fn brute(rows: usize, cols: usize, cost: &[f64], gate: &[f64]) -> f64 {
        fn rec(
            i: usize,
            rows: usize,
            cols: usize,
            cost: &[f64],
            gate: &[f64],
            used: &mut Vec<bool>,
        ) -> f64 {
            if i == rows {
                return 0.0;
            }
            let mut best = gate[i] + rec(i + 1, rows, cols, cost, gate, used);
            for j in 0..cols {
                if !used[j] && cost[i * cols + j] < gate[i] {
                    used[j] = true;
                    best = best.min(cost[i * cols + j] + rec(i + 1, rows, cols, cost, gate, used));
                    used[j] = false;
                }
            }
            best
        }
        rec(0, rows, cols, cost, gate, &mut vec![false; cols])
    }

    #[test]
    fn contested_point_goes_to_the_cheaper_total() {
        // Greedy would give point 0 to marker 0 (cost 1) and leave marker 1 without; optimal swaps.
        let cost = [1.0, 2.0, 1.5, 100.0];
        let gate = [10.0, 10.0];
        assert_eq!(assign_gated(2, 2, &cost, &gate), vec![Some(1), Some(0)]);
    }

    #[test]
    fn never_gives_a_point_twice_and_leaves_ghosts() {
        let cost = [1.0, 1.1, 1.2, 20.0];
        let gate = [5.0, 5.0];
        let a = assign_gated(2, 2, &cost, &gate);
        assert_eq!(a, vec![Some(1), Some(0)]);
        let a = assign_gated(2, 2, &[1.0, 9.0, 1.0, 9.0], &[5.0, 5.0]);
        assert_eq!(a.iter().filter(|x| x.is_some()).count(), 1);
    }

    proptest! {
        #[test]
        fn matches_brute_force(rows in 1usize..5, cols in 1usize..5, seed in proptest::collection::vec(0.0f64..20.0, 16), gates in proptest::collection::vec(1.0f64..15.0, 4)) {
            let cost: Vec<f64> = seed[..rows * cols].to_vec();
            let gate = &gates[..rows];
            let a = assign_gated(rows, cols, &cost, gate);
            let mut seen = vec![false; cols];
            for j in a.iter().flatten() {
                prop_assert!(!seen[*j]);
                seen[*j] = true;
            }
            let got = total(rows, cols, &cost, gate, &a);
            prop_assert!((got - brute(rows, cols, &cost, gate)).abs() < 1e-9);
        }
    }
}
