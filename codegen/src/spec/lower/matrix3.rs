//! Numeric 3×3 matrices, for the checks done at the parameters' defaults.

/// A 3×3 matrix of numbers, `a[i][j]` = entry (i, j).
pub(super) type Matrix3 = [[f64; 3]; 3];

/// The matrix of nine row-major entries.
pub(super) fn from_row_major(entries: &[f64]) -> Matrix3 {
    std::array::from_fn(|i| std::array::from_fn(|j| entries[3 * i + j]))
}

/// `det a`, by cofactor expansion along the first row.
pub(super) fn determinant(a: &Matrix3) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}
