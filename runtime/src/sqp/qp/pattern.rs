//! A sparse matrix pattern in CSC form with the map from entries to slots.

use clarabel::algebra::CscMatrix;

/// A sparse matrix pattern given as `(row, col)` entries (repeats allowed:
/// their values add up), with the map from entries to CSC slots.
#[derive(Clone, Debug)]
pub(crate) struct Pattern {
    matrix: CscMatrix<f64>,
    slot: Vec<usize>,
}

impl Pattern {
    pub(crate) fn new(rows: usize, cols: usize, entries: &[(usize, usize)]) -> Self {
        let mut order: Vec<usize> = (0..entries.len()).collect();
        order.sort_by_key(|&k| (entries[k].1, entries[k].0));
        let mut colptr = vec![0; cols + 1];
        let mut rowval = Vec::new();
        let mut slot = vec![0; entries.len()];
        let mut last = None;
        for &k in &order {
            let (r, c) = entries[k];
            assert!(
                r < rows && c < cols,
                "entry ({r}, {c}) outside {rows}×{cols}"
            );
            if last != Some((r, c)) {
                rowval.push(r);
                colptr[c + 1] += 1;
                last = Some((r, c));
            }
            slot[k] = rowval.len() - 1;
        }
        for c in 0..cols {
            colptr[c + 1] += colptr[c];
        }
        let nnz = rowval.len();
        let matrix = CscMatrix::new(rows, cols, colptr, rowval, vec![0.0; nnz]);
        Pattern { matrix, slot }
    }

    /// The matrix (CSC, rows sorted within each column, no repeats).
    pub(crate) fn matrix(&self) -> &CscMatrix<f64> {
        &self.matrix
    }

    /// Writes entry values (in entry order, one per entry) into the matrix.
    pub(crate) fn set(&mut self, values: impl ExactSizeIterator<Item = f64>) {
        assert_eq!(values.len(), self.slot.len(), "one value per pattern entry");
        self.matrix.nzval.fill(0.0);
        for (&s, v) in self.slot.iter().zip(values) {
            self.matrix.nzval[s] += v;
        }
    }
}
