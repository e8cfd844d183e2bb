//! How far a linear row reaches across a tube: the support function of an
//! ellipsoid, `max_{s ∈ E(q, Q)} gᵀ(s − q) = √(gᵀQg)`.

/// `√(gᵀQg)` for Q row-major n × n (n = `g.len()`); a rounding below 0 gives 0.
pub fn support(shape: &[f64], g: &[f64]) -> f64 {
    let n = g.len();
    let form: f64 = (0..n)
        .map(|a| g[a] * (0..n).map(|b| shape[a * n + b] * g[b]).sum::<f64>())
        .sum();
    form.max(0.0).sqrt()
}
