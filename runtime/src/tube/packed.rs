//! Symmetric matrices stored by their upper triangle, row by row.
//!
//! The tube's shape matrix Q is symmetric, so the transcription keeps only
//! its `n(n+1)/2` upper entries `(i, j)`, `i ≤ j`, in the order
//! `(0,0), (0,1), …, (0,n−1), (1,1), …, (n−1,n−1)`.

/// Number of stored entries of an `n × n` symmetric matrix.
pub const fn packed_len(n: usize) -> usize {
    n * (n + 1) / 2
}

/// Position of entry `(i, j)` (either order) in the packed storage.
pub fn packed_index(n: usize, i: usize, j: usize) -> usize {
    let (i, j) = if i <= j { (i, j) } else { (j, i) };
    i * n - i * (i + 1) / 2 + j
}

/// The upper triangle of the row-major `full` (n × n) into `packed`.
pub fn pack(n: usize, full: &[f64], packed: &mut [f64]) {
    let mut k = 0;
    for i in 0..n {
        for j in i..n {
            packed[k] = full[i * n + j];
            k += 1;
        }
    }
}

/// The symmetric row-major `full` (n × n) from `packed`.
pub fn unpack(n: usize, packed: &[f64], full: &mut [f64]) {
    let mut k = 0;
    for i in 0..n {
        for j in i..n {
            full[i * n + j] = packed[k];
            full[j * n + i] = packed[k];
            k += 1;
        }
    }
}

/// The pairs `(i, j)`, `i ≤ j`, in storage order.
pub fn packed_pairs(n: usize) -> impl Iterator<Item = (usize, usize)> {
    (0..n).flat_map(move |i| (i..n).map(move |j| (i, j)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_pack_and_unpack_agree() {
        let n = 4;
        let full: Vec<f64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k / n, k % n);
                (i.min(j) * 10 + i.max(j)) as f64
            })
            .collect();
        let mut p = vec![0.0; packed_len(n)];
        pack(n, &full, &mut p);
        for (k, (i, j)) in packed_pairs(n).enumerate() {
            assert_eq!(packed_index(n, i, j), k);
            assert_eq!(packed_index(n, j, i), k);
            assert_eq!(p[k], full[i * n + j]);
        }
        let mut back = vec![0.0; n * n];
        unpack(n, &p, &mut back);
        assert_eq!(back, full);
    }
}
