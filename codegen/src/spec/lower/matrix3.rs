//! Numeric 3×3 matrices, for the checks done at the parameters' defaults.

/// A 3×3 matrix of numbers, `a[i][j]` = entry (i, j).
pub(super) type Matrix3 = [[f64; 3]; 3];

/// `det a`, by cofactor expansion along the first row.
pub(super) fn determinant(a: &Matrix3) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}
