//! The Hungarian algorithm (Kuhn-Munkres) for minimum-cost assignment, O(n²m) for n rows and
//! m ≥ n columns: shortest augmenting paths with row and column potentials (the formulation
//! of Jonker-Volgenant and of most textbooks). Plain and dense: the matrices vigil assigns
//! are a frame's boxes (tens) or a sequence's tracks (hundreds).

/// A dense cost matrix, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct CostMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl CostMatrix {
    /// A `rows x cols` matrix filled with `value`.
    pub fn new(rows: usize, cols: usize, value: f64) -> Self {
        CostMatrix {
            rows,
            cols,
            data: vec![value; rows * cols],
        }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.cols + c]
    }

    pub fn set(&mut self, r: usize, c: usize, value: f64) {
        self.data[r * self.cols + c] = value;
    }

    fn transposed(&self) -> CostMatrix {
        let mut t = CostMatrix::new(self.cols, self.rows, 0.0);
        for r in 0..self.rows {
            for c in 0..self.cols {
                t.set(c, r, self.get(r, c));
            }
        }
        t
    }
}

/// A minimum-cost assignment of a matrix with finite costs: `min(rows, cols)` pairs
/// `(row, col)`, each row and each column used at most once, sorted by row.
pub fn min_cost_assignment(cost: &CostMatrix) -> Vec<(usize, usize)> {
    if cost.rows == 0 || cost.cols == 0 {
        return Vec::new();
    }
    if cost.rows > cost.cols {
        let mut pairs: Vec<(usize, usize)> = min_cost_assignment(&cost.transposed())
            .into_iter()
            .map(|(c, r)| (r, c))
            .collect();
        pairs.sort_unstable();
        return pairs;
    }
    let col_of_row = solve_wide(cost);
    col_of_row.into_iter().enumerate().collect()
}

/// The assignment for `rows <= cols`: the column of each row.
fn solve_wide(cost: &CostMatrix) -> Vec<usize> {
    let (n, m) = (cost.rows, cost.cols);
    // 1-based throughout; index 0 is the virtual start of each augmenting path.
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; m + 1];
    // row_of[j]: the row assigned to column j (0 = none).
    let mut row_of = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    let mut min_slack = vec![f64::INFINITY; m + 1];
    let mut used = vec![false; m + 1];
    for i in 1..=n {
        row_of[0] = i;
        let mut j0 = 0;
        min_slack.fill(f64::INFINITY);
        used.fill(false);
        loop {
            used[j0] = true;
            let i0 = row_of[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=m {
                if used[j] {
                    continue;
                }
                let slack = cost.get(i0 - 1, j - 1) - u[i0] - v[j];
                if slack < min_slack[j] {
                    min_slack[j] = slack;
                    way[j] = j0;
                }
                if min_slack[j] < delta {
                    delta = min_slack[j];
                    j1 = j;
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[row_of[j]] += delta;
                    v[j] -= delta;
                } else {
                    min_slack[j] -= delta;
                }
            }
            j0 = j1;
            if row_of[j0] == 0 {
                break;
            }
        }
        // Flip the augmenting path back to its start.
        while j0 != 0 {
            let j1 = way[j0];
            row_of[j0] = row_of[j1];
            j0 = j1;
        }
    }
    let mut col_of = vec![0usize; n];
    for j in 1..=m {
        if row_of[j] != 0 {
            col_of[row_of[j] - 1] = j - 1;
        }
    }
    col_of
}

/// Assignment where some pairs are forbidden (`None`): as many allowed pairs as possible,
/// and among those the cheapest. Forbidden pairs become one large finite cost, chosen so that
/// taking one of them always costs more than any assignment without it (the construction
/// py-motmetrics uses, so ties between the two tools are the only source of difference).
pub fn assign_allowed(
    rows: usize,
    cols: usize,
    cost: impl Fn(usize, usize) -> Option<f64>,
) -> Vec<(usize, usize)> {
    let mut max_abs: Option<f64> = None;
    for r in 0..rows {
        for c in 0..cols {
            if let Some(x) = cost(r, c) {
                max_abs = Some(max_abs.unwrap_or(0.0).max(x.abs()));
            }
        }
    }
    let Some(max_abs) = max_abs else {
        return Vec::new();
    };
    let c = max_abs + 1.0;
    let large = 2.0 * rows.min(cols) as f64 * c + 1.0;
    let mut m = CostMatrix::new(rows, cols, large);
    for r in 0..rows {
        for col in 0..cols {
            if let Some(x) = cost(r, col) {
                m.set(r, col, x);
            }
        }
    }
    min_cost_assignment(&m)
        .into_iter()
        .filter(|&(r, c)| cost(r, c).is_some())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn total(m: &CostMatrix, pairs: &[(usize, usize)]) -> f64 {
        pairs.iter().map(|&(r, c)| m.get(r, c)).sum()
    }

    /// Every way of giving each of the first `k` rows a distinct column (`k = min(rows,
    /// cols)` after transposing so rows <= cols): the naive reference.
    fn brute_force(m: &CostMatrix) -> f64 {
        fn go(m: &CostMatrix, r: usize, used: &mut Vec<bool>, best: &mut f64, acc: f64) {
            if r == m.rows() {
                *best = best.min(acc);
                return;
            }
            for c in 0..m.cols() {
                if !used[c] {
                    used[c] = true;
                    go(m, r + 1, used, best, acc + m.get(r, c));
                    used[c] = false;
                }
            }
        }
        let m = if m.rows() > m.cols() {
            m.transposed()
        } else {
            m.clone()
        };
        let mut best = f64::INFINITY;
        go(&m, 0, &mut vec![false; m.cols()], &mut best, 0.0);
        if m.rows() == 0 { 0.0 } else { best }
    }

    /// Best (allowed pairs, cost) over all partial assignments: maximise the count, then
    /// minimise the cost.
    fn brute_force_allowed(rows: usize, cols: usize, cost: &[Option<f64>]) -> (usize, f64) {
        fn go(
            r: usize,
            rows: usize,
            cols: usize,
            cost: &[Option<f64>],
            used: &mut Vec<bool>,
            acc: (usize, f64),
            best: &mut (usize, f64),
        ) {
            if r == rows {
                if acc.0 > best.0 || (acc.0 == best.0 && acc.1 < best.1) {
                    *best = acc;
                }
                return;
            }
            go(r + 1, rows, cols, cost, used, acc, best);
            for c in 0..cols {
                if let (false, Some(x)) = (used[c], cost[r * cols + c]) {
                    used[c] = true;
                    go(r + 1, rows, cols, cost, used, (acc.0 + 1, acc.1 + x), best);
                    used[c] = false;
                }
            }
        }
        let mut best = (0, 0.0);
        go(
            0,
            rows,
            cols,
            cost,
            &mut vec![false; cols],
            (0, 0.0),
            &mut best,
        );
        best
    }

    fn check_valid(pairs: &[(usize, usize)], rows: usize, cols: usize) {
        let mut rs: Vec<_> = pairs.iter().map(|p| p.0).collect();
        let mut cs: Vec<_> = pairs.iter().map(|p| p.1).collect();
        rs.dedup();
        cs.sort_unstable();
        cs.dedup();
        assert_eq!(rs.len(), pairs.len(), "a row is used twice");
        assert_eq!(cs.len(), pairs.len(), "a column is used twice");
        assert!(pairs.iter().all(|&(r, c)| r < rows && c < cols));
    }

    #[test]
    fn literal_3x3() {
        let mut m = CostMatrix::new(3, 3, 0.0);
        for (i, x) in [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0]
            .into_iter()
            .enumerate()
        {
            m.set(i / 3, i % 3, x);
        }
        assert_eq!(min_cost_assignment(&m), vec![(0, 1), (1, 0), (2, 2)]);
    }

    #[test]
    fn tall_matrix_assigns_every_column() {
        let mut m = CostMatrix::new(3, 1, 0.0);
        m.set(0, 0, 5.0);
        m.set(1, 0, 1.0);
        m.set(2, 0, 3.0);
        assert_eq!(min_cost_assignment(&m), vec![(1, 0)]);
    }

    #[test]
    fn forbidden_pairs_never_chosen() {
        // Row 0 may only take column 1; the cheap (0, 0) is forbidden.
        let cost = [None, Some(0.9), Some(0.1), Some(0.2)];
        let pairs = assign_allowed(2, 2, |r, c| cost[r * 2 + c]);
        assert_eq!(pairs, vec![(0, 1), (1, 0)]);
        assert!(assign_allowed(2, 2, |_, _| None).is_empty());
    }

    proptest! {
        #[test]
        fn matches_brute_force(rows in 0usize..6, cols in 0usize..6, seed in prop::collection::vec(-50i32..50, 36)) {
            let mut m = CostMatrix::new(rows, cols, 0.0);
            for r in 0..rows {
                for c in 0..cols {
                    m.set(r, c, f64::from(seed[r * 6 + c]) / 4.0);
                }
            }
            let pairs = min_cost_assignment(&m);
            check_valid(&pairs, rows, cols);
            prop_assert_eq!(pairs.len(), rows.min(cols));
            prop_assert!((total(&m, &pairs) - brute_force(&m)).abs() < 1e-9);
        }

        #[test]
        fn allowed_matches_brute_force(rows in 0usize..5, cols in 0usize..5, seed in prop::collection::vec(prop::option::of(0u32..100), 25)) {
            let cost: Vec<Option<f64>> = (0..rows * cols)
                .map(|i| seed[i].map(|x| f64::from(x) / 100.0))
                .collect();
            let pairs = assign_allowed(rows, cols, |r, c| cost[r * cols + c]);
            check_valid(&pairs, rows, cols);
            let (count, best) = brute_force_allowed(rows, cols, &cost);
            let got: f64 = pairs.iter().map(|&(r, c)| cost[r * cols + c].unwrap()).sum();
            prop_assert_eq!(pairs.len(), count);
            prop_assert!((got - best).abs() < 1e-9, "cost {} vs brute force {}", got, best);
        }
    }
}
