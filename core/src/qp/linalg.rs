//! Small dense kernels of the QP solver: dot products with independent
//! accumulators (so that the compiler can keep several lanes busy: it may not
//! reassociate a single floating-point sum), `axpy`, and the Cholesky
//! factorisation with its two triangular solves, all on row-major storage
//! with a fixed row stride (the capacity) and a run-time size.
//!
//! Every function takes slices whose lengths its caller has already checked;
//! the loops are written with iterators (`zip`) so that no index can go out
//! of bounds whatever the lengths are.

/// `a · b` over the shorter of the two slices, with four accumulators.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    let mut s = [0.0f64; 4];
    for (x, y) in (&mut ca).zip(&mut cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    (s[0] + s[2]) + (s[1] + s[3]) + tail
}

/// `y += alpha * x` over the shorter of the two slices.
#[inline]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Cholesky factorisation `H = Rᵀ R` of the leading `n x n` block,
/// reading only the lower triangle of `h`: `r` receives the upper factor `R`
/// (row-major, stride `N`) and `l` its transpose `L = Rᵀ` (so that both
/// triangular solves run along contiguous rows); `inv_diag[i] = 1 / R[i][i]`.
/// Outer-product (right-looking) form: every inner loop is an `axpy`.
///
/// Returns `Err(i)` with the first row whose pivot is not larger than
/// `tol * max_j H[j][j]` (not positive definite to working precision).
pub(crate) fn cholesky<const N: usize>(
    h: &[[f64; N]; N],
    n: usize,
    tol: f64,
    r: &mut [[f64; N]; N],
    l: &mut [[f64; N]; N],
    inv_diag: &mut [f64; N],
) -> Result<(), usize> {
    let n = n.min(N);
    let mut dmax = 0.0f64;
    for i in 0..n {
        dmax = dmax.max(h[i][i].abs());
        // Upper triangle of R starts as the lower triangle of H, transposed.
        for j in i..n {
            r[i][j] = h[j][i];
        }
    }
    let floor = tol * dmax;
    for k in 0..n {
        let (done, rest) = r.split_at_mut(k + 1);
        let rk = &mut done[k];
        let s = rk[k];
        if s.is_nan() || s <= floor || s <= 0.0 {
            return Err(k);
        }
        let d = libm::sqrt(s);
        let inv = 1.0 / d;
        rk[k] = d;
        inv_diag[k] = inv;
        for v in &mut rk[k + 1..n] {
            *v *= inv;
        }
        // Trailing update: row i (> k) loses R[k][i] * R[k][i..].
        for (off, ri) in rest.iter_mut().take(n - k - 1).enumerate() {
            let i = k + 1 + off;
            axpy(-rk[i], &rk[i..n], &mut ri[i..n]);
        }
    }
    for i in 0..n {
        for j in 0..=i {
            l[i][j] = r[j][i];
        }
    }
    Ok(())
}

/// Solves `Rᵀ y = b` (i.e. `L y = b`) in place (`y` holds `b` on entry),
/// rows `start..n`; the entries `y[..start]` are taken as zero (and left
/// untouched). Column-oriented over the rows of `R`: one `axpy` per row.
#[inline]
pub(crate) fn forward<const N: usize>(
    r: &[[f64; N]; N],
    inv_diag: &[f64; N],
    n: usize,
    start: usize,
    y: &mut [f64; N],
) {
    let n = n.min(N);
    for j in start..n {
        let yj = y[j] * inv_diag[j];
        y[j] = yj;
        axpy(-yj, &r[j][j + 1..n], &mut y[j + 1..n]);
    }
}

/// Solves `L' x = y` (i.e. `R x = y`) in place (`x` holds `y` on entry),
/// column-oriented so the inner loop is an `axpy` over a row of `L`.
#[inline]
pub(crate) fn backward<const N: usize>(
    l: &[[f64; N]; N],
    inv_diag: &[f64; N],
    n: usize,
    x: &mut [f64; N],
) {
    let n = n.min(N);
    for i in (0..n).rev() {
        let xi = x[i] * inv_diag[i];
        x[i] = xi;
        axpy(-xi, &l[i][..i], &mut x[..i]);
    }
}
