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

/// Cholesky factorisation `H = L L'` of the leading `n x n` block, reading
/// only the lower triangle of `h` and writing the lower triangle of `l`
/// (row-major, stride `N`); `inv_diag[i] = 1 / L[i][i]`.
///
/// Returns `Err(i)` with the first row whose pivot is not larger than
/// `tol * max_j H[j][j]` (not positive definite to working precision).
pub(crate) fn cholesky<const N: usize>(
    h: &[[f64; N]; N],
    n: usize,
    tol: f64,
    l: &mut [[f64; N]; N],
    inv_diag: &mut [f64; N],
) -> Result<(), usize> {
    let n = n.min(N);
    let mut dmax = 0.0f64;
    for (i, row) in h.iter().enumerate().take(n) {
        if let Some(&d) = row.get(i) {
            dmax = dmax.max(d.abs());
        }
    }
    let floor = tol * dmax;
    for i in 0..n {
        // Row i of L: L[i][j] = (H[i][j] - L[i][..j] . L[j][..j]) / L[j][j].
        let (done, rest) = l.split_at_mut(i);
        let Some(li) = rest.first_mut() else {
            return Err(i);
        };
        let hi = &h[i];
        for j in 0..i {
            let lj = &done[j];
            let s = hi[j] - dot(&li[..j], &lj[..j]);
            li[j] = s * inv_diag[j];
        }
        let s = hi[i] - dot(&li[..i], &li[..i]);
        // `!(s > floor)` also catches NaN.
        if s.is_nan() || s <= floor || s <= 0.0 {
            return Err(i);
        }
        let d = libm::sqrt(s);
        li[i] = d;
        inv_diag[i] = 1.0 / d;
    }
    Ok(())
}

/// Solves `L y = b` in place (`y` holds `b` on entry), rows `start..n`;
/// the entries `y[..start]` are taken as zero (and left untouched).
#[inline]
pub(crate) fn forward<const N: usize>(
    l: &[[f64; N]; N],
    inv_diag: &[f64; N],
    n: usize,
    start: usize,
    y: &mut [f64; N],
) {
    let n = n.min(N);
    for i in start..n {
        let s = y[i] - dot(&l[i][start..i], &y[start..i]);
        y[i] = s * inv_diag[i];
    }
}

/// Solves `L' x = y` in place (`x` holds `y` on entry), column-oriented so
/// the inner loop is an `axpy` over a row of `L`.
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
