//! A compact byte encoding of QPs, for the fuzz target `qp_solve`
//! (`core/fuzz/`) and the test that replays its corpus on stable Rust.
//!
//! Any byte string decodes to some [`Problem`] (missing bytes read as zero):
//!
//! | bytes | meaning |
//! | --- | --- |
//! | 0, 1, 2 | `n`, `me`, `mi`, each modulo capacity + 1 |
//! | 3 | flags: bit 0 `H = BᵀB + δI` from `B` (else raw lower triangle), bit 1 raw `f64` values (else small ones), bit 2 ordered sides (`u = l + |w|`), bit 3 no bounds |
//! | rest | values, in the order `H` (or `B`), `f`, `A_eq`, `b_eq`, `A`, sides, bounds |
//!
//! A small value is one byte: `b as i8 / 8`, except `0x7f` = `+inf`,
//! `0x80` = `-inf` (kept only where infinities are meaningful, i.e. in sides
//! and bounds; elsewhere they read as `±16`). A raw value is 8 little-endian
//! bytes (any bit pattern: NaN, infinities, subnormals).
use super::{Problem, Settings, Solution, Status, Workspace};

/// Reads values from the byte string (zero once exhausted).
struct Reader<'a> {
    bytes: &'a [u8],
    raw: bool,
}

impl Reader<'_> {
    fn byte(&mut self) -> u8 {
        match self.bytes.split_first() {
            Some((&b, rest)) => {
                self.bytes = rest;
                b
            }
            None => 0,
        }
    }

    /// A value where infinities are allowed (sides, bounds).
    fn side(&mut self) -> f64 {
        if self.raw {
            let mut b = [0u8; 8];
            for x in &mut b {
                *x = self.byte();
            }
            f64::from_le_bytes(b)
        } else {
            match self.byte() {
                0x7f => f64::INFINITY,
                0x80 => f64::NEG_INFINITY,
                b => f64::from(b as i8) / 8.0,
            }
        }
    }

    /// A value of a matrix or vector (infinities only in raw mode).
    fn value(&mut self) -> f64 {
        let v = self.side();
        if !self.raw && v.is_infinite() {
            16.0f64.copysign(v)
        } else {
            v
        }
    }
}

/// Decodes `bytes` into `p` (every field is overwritten).
pub fn decode_problem<const N: usize, const ME: usize, const MI: usize>(
    bytes: &[u8],
    p: &mut Problem<N, ME, MI>,
) {
    let mut r = Reader { bytes, raw: false };
    let n = usize::from(r.byte()) % (N + 1);
    let me = usize::from(r.byte()) % (ME + 1);
    let mi = usize::from(r.byte()) % (MI + 1);
    let flags = r.byte();
    r.raw = flags & 2 != 0;
    *p = Problem::new();
    p.n = n;
    p.me = me;
    p.mi = mi;
    if flags & 1 != 0 {
        // H = BᵀB + δI with B from the bytes: positive definite.
        let mut b = [[0.0f64; N]; N];
        for row in b.iter_mut().take(n) {
            for x in row.iter_mut().take(n) {
                *x = r.value();
            }
        }
        let delta = 1e-3 + f64::from(r.byte()) / 64.0;
        for i in 0..n {
            for j in 0..=i {
                let mut s: f64 = b.iter().take(n).map(|bk| bk[i] * bk[j]).sum();
                if i == j {
                    s += delta;
                }
                p.h[i][j] = s;
                p.h[j][i] = s;
            }
        }
    } else {
        for i in 0..n {
            for j in 0..=i {
                let v = r.value();
                p.h[i][j] = v;
                p.h[j][i] = v;
            }
        }
    }
    for x in p.f.iter_mut().take(n) {
        *x = r.value();
    }
    for i in 0..me {
        for j in 0..n {
            p.a_eq[i][j] = r.value();
        }
        p.b_eq[i] = r.value();
    }
    for row in p.a.iter_mut().take(mi) {
        for x in row.iter_mut().take(n) {
            *x = r.value();
        }
    }
    let ordered = flags & 4 != 0;
    for i in 0..mi {
        let lo = r.side();
        let w = r.side();
        p.l[i] = lo;
        p.u[i] = if ordered { lo + w.abs() } else { w };
    }
    if flags & 8 == 0 {
        for j in 0..n {
            let lo = r.side();
            let w = r.side();
            p.lb[j] = lo;
            p.ub[j] = if ordered { lo + w.abs() } else { w };
        }
    }
}

/// Capacities of the fuzz target's instantiation.
pub const FUZZ_N: usize = 12;
/// Equality capacity of the fuzz target.
pub const FUZZ_ME: usize = 8;
/// Row capacity of the fuzz target.
pub const FUZZ_MI: usize = 16;

/// The fuzz target's body: decodes `bytes`, solves cold, then warm (the
/// same problem again), and checks the invariants that hold for any input:
/// the iteration cap, a finite `x` for `Optimal`, and a warm solve that
/// agrees with the cold one on the status class. Returns the cold solve's
/// summary, or the broken invariant.
pub fn fuzz_case(bytes: &[u8]) -> Result<Solution, &'static str> {
    let mut p = Problem::<FUZZ_N, FUZZ_ME, FUZZ_MI>::new();
    decode_problem(bytes, &mut p);
    let mut ws = Workspace::<FUZZ_N, FUZZ_ME, FUZZ_MI>::new();
    let s = Settings {
        max_iter: 100,
        ..Settings::default()
    };
    let cold = ws.solve(&p, &s);
    if cold.iterations > s.max_iter {
        return Err("iterations above the cap");
    }
    if cold.status == Status::Optimal && !ws.x().iter().all(|v| v.is_finite()) {
        return Err("Optimal with a non-finite x");
    }
    let warm = ws.solve(&p, &s);
    if warm.iterations > s.max_iter {
        return Err("iterations above the cap (warm)");
    }
    if matches!(
        cold.status,
        Status::InvalidInput(_) | Status::NotPositiveDefinite { .. }
    ) && core::mem::discriminant(&warm.status) != core::mem::discriminant(&cold.status)
    {
        return Err("input checks differ between cold and warm solves");
    }
    Ok(cold)
}
