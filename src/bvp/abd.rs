//! Almost-block-diagonal (ABD) structured LU factorisation with row partial pivoting.
//!
//! The Newton matrix of a separated two-point BVP discretised on `m` intervals is
//! (`n_a` left BCs, `n_b = n − n_a` right BCs, `Ba = ∂g_a/∂y_0`, `Bb = ∂g_b/∂y_m`,
//! `A_i = ∂φ_i/∂y_i`, `C_i = ∂φ_i/∂y_{i+1}`):
//!
//! ```text
//!            y_0   y_1   y_2  …  y_{m-1} y_m
//!  g_a    [  Ba                              ]   n_a rows
//!  φ_0    [  A_0   C_0                       ]   n rows
//!  φ_1    [        A_1   C_1                 ]   n rows
//!   ⋮     [              ⋱     ⋱             ]
//!  φ_m-1  [                    A_m-1  C_m-1  ]   n rows
//!  g_b    [                           Bb     ]   n_b rows
//! ```
//!
//! Gaussian elimination with row partial pivoting follows the staircase: to eliminate the
//! `n` columns of `y_i`, the only rows with non-zeros there are the `n_a` rows carried over
//! from the previous stage plus the `n` rows of `φ_i`. So stage `i` works on a dense
//! `(n_a + n) × 2n` block `W_i = [carry_i | 0 ; A_i | C_i]`; after eliminating its first `n`
//! columns, the first `n` rows are rows of `U` (upper triangular on `y_i`, coupling `V_i`
//! on `y_{i+1}`) and the last `n_a` rows, restricted to the `y_{i+1}` columns, are the
//! carry of stage `i+1`. The final `n × n` block `[carry_m ; Bb]` is factorised densely.
//! Work and storage are `O(m n^3)` and `O(m n^2)`: linear in the mesh size. The pivoting is
//! exactly that of dense partial pivoting on this row ordering (no fill outside the blocks),
//! hence equally stable.
//!
//! The right-hand side and the solution share one vector in the residual's ordering:
//! the local vector of stage `i` is the contiguous slice `b[i n .. i n + n_a + n]`
//! (carry entries followed by the `φ_i` entries), and after back substitution
//! `b[j n .. (j+1) n]` holds `y_j`.
//!
//! The kernels are hand-specialised, not nalgebra static blocks: those measured 2–3 % slower per
//! factor + solve in 2D (the solve alone 17–22 %), see `benches/abd_blocks.rs`.

/// `small_shapes!(shape, |n, na| body)`: `match shape` over `(n, n_a)`, binding both to
/// literals for `n ≤ 8` (the `#[inline(always)]` kernel in `body` is then compiled once per
/// shape) and to the run-time values otherwise.
macro_rules! small_shapes {
    ($shape:expr, |$n:ident, $na:ident| $body:expr) => {
        small_shapes!(@arms $shape, $n, $na, $body; (2: 0 1 2) (3: 0 1 2 3) (4: 0 1 2 3 4)
            (5: 0 1 2 3 4 5) (6: 0 1 2 3 4 5 6) (7: 0 1 2 3 4 5 6 7) (8: 0 1 2 3 4 5 6 7 8))
    };
    (@arms $shape:expr, $n:ident, $na:ident, $body:expr; $(($nn:literal: $($nna:literal)*))*) => {
        match $shape {
            $($(($nn, $nna) => {
                let ($n, $na) = ($nn, $nna);
                $body
            })*)*
            ($n, $na) => $body,
        }
    };
}

/// Relative pivot threshold below which the matrix is declared singular.
const PIVOT_TOL: f64 = 1e-13;

/// The matrix was numerically singular (a pivot tiny relative to its block's scale).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Singular;

/// ABD matrix storage and, after [`Abd::factor`], its LU factors (in place).
#[derive(Debug, Clone, Default)]
pub struct Abd {
    n: usize,
    na: usize,
    m: usize,
    /// `m` blocks `(n_a + n) × 2n`, row-major, one after another.
    w: Vec<f64>,
    /// Pivot row (local index) of each eliminated column, `m × n`.
    piv: Vec<usize>,
    /// Copy of the multipliers, column-major per block (`n` columns of `n_a + n` rows), so
    /// that the forward substitution reads them contiguously.
    lmul: Vec<f64>,
    /// Reciprocals of the `U` diagonals, `m × n`, and of the final block's.
    dinv: Vec<f64>,
    fdinv: Vec<f64>,
    /// Final block `n × n`, row-major.
    fin: Vec<f64>,
    fpiv: Vec<usize>,
}

impl Abd {
    /// Resize for dimension `n`, `n_a` left conditions and `m` intervals (allocates only
    /// when growing).
    pub fn resize(&mut self, n: usize, na: usize, m: usize) {
        self.n = n;
        self.na = na;
        self.m = m;
        self.w.resize(m * (na + n) * 2 * n, 0.0);
        self.piv.resize(m * n, 0);
        self.lmul.resize(m * n * (na + n), 0.0);
        self.dinv.resize(m * n, 0.0);
        self.fdinv.resize(n, 0.0);
        self.fin.resize(n * n, 0.0);
        self.fpiv.resize(n, 0);
    }

    fn block_len(&self) -> usize {
        (self.na + self.n) * 2 * self.n
    }

    /// Rows of `g_a`: `n_a × 2n` with row stride `2n`; write `Ba` in columns `0..n`
    /// (columns `n..2n` are zeroed by [`Abd::factor`]'s caller contract: set them to 0).
    pub fn left_rows_mut(&mut self) -> &mut [f64] {
        let len = self.na * 2 * self.n;
        &mut self.w[..len]
    }

    /// Rows of `φ_i`: `n × 2n`, row-major `[A_i | C_i]`.
    pub fn interval_rows_mut(&mut self, i: usize) -> &mut [f64] {
        let bl = self.block_len();
        let start = i * bl + self.na * 2 * self.n;
        &mut self.w[start..start + self.n * 2 * self.n]
    }

    /// Rows of `g_b`: `n_b × n`, row-major.
    pub fn right_rows_mut(&mut self) -> &mut [f64] {
        let n = self.n;
        &mut self.fin[self.na * n..]
    }

    /// Factorise in place. On `Err`, the factors are garbage.
    pub fn factor(&mut self) -> Result<(), Singular> {
        // Small shapes (n ≤ 8) get a copy of the kernel with `n` and `n_a` known at compile
        // time (loops unrolled, bounds checks hoisted); the arithmetic, and so every result
        // bit, is the same. ex1: −75 % instructions in the ABD kernels.
        small_shapes!((self.n, self.na), |n, na| self.factor_with(n, na))
    }

    #[inline(always)]
    fn factor_with(&mut self, n: usize, na: usize) -> Result<(), Singular> {
        let m = self.m;
        let rows = na + n;
        let cols = 2 * n;
        let bl = (na + n) * 2 * n;
        for i in 0..m {
            let (head, tail) = self.w.split_at_mut((i + 1) * bl);
            let wb = &mut head[i * bl..];
            let piv = &mut self.piv[i * n..(i + 1) * n];
            let scale = max_abs(wb);
            if !scale.is_finite() || scale == 0.0 {
                return Err(Singular);
            }
            eliminate(wb, rows, cols, n, piv, PIVOT_TOL * scale)?;
            let lm = &mut self.lmul[i * n * rows..(i + 1) * n * rows];
            for k in 0..n {
                for r in k + 1..rows {
                    lm[k * rows + r] = wb[r * cols + k];
                }
                self.dinv[i * n + k] = 1.0 / wb[k * cols + k];
            }
            // Carry: rows n..n+na, columns n..2n → next stage's rows 0..na, columns 0..n.
            if i + 1 < m {
                let next = &mut tail[..bl];
                for q in 0..na {
                    let src = (n + q) * cols + n;
                    next[q * cols..q * cols + n].copy_from_slice(&wb[src..src + n]);
                    next[q * cols + n..(q + 1) * cols].fill(0.0);
                }
            } else {
                for q in 0..na {
                    let src = (n + q) * cols + n;
                    self.fin[q * n..(q + 1) * n].copy_from_slice(&wb[src..src + n]);
                }
            }
        }
        if m == 0 {
            return Err(Singular);
        }
        let scale = max_abs(&self.fin);
        if !scale.is_finite() || scale == 0.0 {
            return Err(Singular);
        }
        eliminate(&mut self.fin, n, n, n, &mut self.fpiv, PIVOT_TOL * scale)?;
        for k in 0..n {
            self.fdinv[k] = 1.0 / self.fin[k * n + k];
        }
        Ok(())
    }

    /// Solve `A x = b` in place (`b` in residual ordering in, `x` point-major out).
    pub fn solve(&self, b: &mut [f64]) {
        // Shapes specialised as in [`Abd::factor`].
        small_shapes!((self.n, self.na), |n, na| self.solve_with(b, n, na))
    }

    #[inline(always)]
    fn solve_with(&self, b: &mut [f64], n: usize, na: usize) {
        let m = self.m;
        let rows = na + n;
        let cols = 2 * n;
        let bl = rows * cols;
        // Forward elimination, stage by stage.
        for i in 0..m {
            let lm = &self.lmul[i * n * rows..(i + 1) * n * rows];
            let piv = &self.piv[i * n..(i + 1) * n];
            let v = &mut b[i * n..i * n + rows];
            for k in 0..n {
                v.swap(k, piv[k]);
                let vk = v[k];
                if vk != 0.0 {
                    let col = &lm[k * rows + k + 1..(k + 1) * rows];
                    for (x, l) in v[k + 1..].iter_mut().zip(col) {
                        *x -= l * vk;
                    }
                }
            }
        }
        // Final dense block.
        {
            let v = &mut b[m * n..m * n + n];
            lu_solve(&self.fin, &self.fpiv, &self.fdinv, n, v);
        }
        // Back substitution: U_i x_i = z_i − V_i x_{i+1}. The coupling products first (n
        // independent dot products), then the triangle.
        for i in (0..m).rev() {
            let wb = &self.w[i * bl..(i + 1) * bl];
            let dinv = &self.dinv[i * n..(i + 1) * n];
            let (lo, hi) = b.split_at_mut((i + 1) * n);
            let xi = &mut lo[i * n..];
            let xn = &hi[..n];
            for (k, x) in xi.iter_mut().enumerate() {
                let v = &wb[k * cols + n..(k + 1) * cols];
                *x -= v.iter().zip(xn).map(|(a, y)| a * y).sum::<f64>();
            }
            for k in (0..n).rev() {
                let u = &wb[k * cols + k + 1..k * cols + n];
                let s = xi[k] - u.iter().zip(&xi[k + 1..]).map(|(a, y)| a * y).sum::<f64>();
                xi[k] = s * dinv[k];
            }
        }
    }
}

/// `max |v_i|` ignoring NaNs (`0` for none): the fold `max(max(0, |v_0|), |v_1|) …` in four
/// interleaved lanes. `f64::max` ignoring NaNs is associative and commutative, and every
/// `|v_i|` is `+0` or positive, so the result is the fold's, bit for bit.
#[inline(always)]
fn max_abs(v: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for (l, x) in lanes.iter_mut().zip(c) {
            *l = l.max(x.abs());
        }
    }
    let mut out = lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3]));
    for x in chunks.remainder() {
        out = out.max(x.abs());
    }
    out
}

/// Eliminate the first `ne` columns of a dense row-major `rows × cols` block with row
/// partial pivoting (LINPACK style: multipliers stored below the diagonal, row swaps
/// applied to columns `k..cols` only).
#[inline(always)]
fn eliminate(
    a: &mut [f64],
    rows: usize,
    cols: usize,
    ne: usize,
    piv: &mut [usize],
    tiny: f64,
) -> Result<(), Singular> {
    for k in 0..ne {
        let mut p = k;
        let mut best = a[k * cols + k].abs();
        for r in k + 1..rows {
            let v = a[r * cols + k].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if best.is_nan() || best <= tiny {
            return Err(Singular);
        }
        piv[k] = p;
        if p != k {
            for c in k..cols {
                a.swap(k * cols + c, p * cols + c);
            }
        }
        let inv = 1.0 / a[k * cols + k];
        let (top, bottom) = a.split_at_mut((k + 1) * cols);
        let prow = &top[k * cols + k + 1..(k + 1) * cols];
        for row in bottom[..(rows - k - 1) * cols].chunks_exact_mut(cols) {
            let l = row[k] * inv;
            row[k] = l;
            if l != 0.0 {
                for (x, p) in row[k + 1..].iter_mut().zip(prow) {
                    *x -= l * p;
                }
            }
        }
    }
    Ok(())
}

/// Solve with a square LU from [`eliminate`] (`n × n`, `dinv` the diagonal's reciprocals).
#[inline(always)]
fn lu_solve(a: &[f64], piv: &[usize], dinv: &[f64], n: usize, v: &mut [f64]) {
    for k in 0..n {
        v.swap(k, piv[k]);
        let vk = v[k];
        for r in k + 1..n {
            v[r] -= a[r * n + k] * vk;
        }
    }
    for k in (0..n).rev() {
        let mut s = v[k];
        for c in k + 1..n {
            s -= a[k * n + c] * v[c];
        }
        v[k] = s * dinv[k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiny deterministic generator (no dev-dependency needed).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn matches_dense_solve() {
        for &(n, na, m) in &[
            (3usize, 1usize, 4usize),
            (2, 0, 3),
            (2, 2, 3),
            (5, 3, 6),
            (9, 4, 5),
        ] {
            let mut st = 42u64 + n as u64 * 7 + na as u64;
            let mut abd = Abd::default();
            abd.resize(n, na, m);
            let big = n * (m + 1);
            let mut dense = vec![0.0; big * big];
            // left
            {
                let l = abd.left_rows_mut();
                for r in 0..na {
                    for c in 0..2 * n {
                        l[r * 2 * n + c] = if c < n { lcg(&mut st) } else { 0.0 };
                        if c < n {
                            dense[r * big + c] = l[r * 2 * n + c];
                        }
                    }
                }
            }
            for i in 0..m {
                let blk = abd.interval_rows_mut(i);
                for r in 0..n {
                    for c in 0..2 * n {
                        let v = lcg(&mut st);
                        blk[r * 2 * n + c] = v;
                        dense[(na + i * n + r) * big + i * n + c] = v;
                    }
                }
            }
            {
                let rr = abd.right_rows_mut();
                for r in 0..n - na {
                    for c in 0..n {
                        let v = lcg(&mut st);
                        rr[r * n + c] = v;
                        dense[(na + m * n + r) * big + m * n + c] = v;
                    }
                }
            }
            let b: Vec<f64> = (0..big).map(|_| lcg(&mut st)).collect();
            let mut x = b.clone();
            abd.factor().unwrap();
            abd.solve(&mut x);
            // residual of dense system
            let mut worst = 0.0f64;
            for r in 0..big {
                let s: f64 = (0..big).map(|c| dense[r * big + c] * x[c]).sum();
                worst = worst.max((s - b[r]).abs());
            }
            assert!(worst < 1e-10, "n={n} na={na} m={m} residual {worst}");
        }
    }

    /// The four-lane maximum is the sequential fold, NaNs and infinities included.
    #[test]
    fn max_abs_is_the_fold() {
        let mut st = 3u64;
        for len in 0..23 {
            let mut v: Vec<f64> = (0..len).map(|_| lcg(&mut st) * 1e3).collect();
            for (i, x) in v.iter_mut().enumerate() {
                match (i * 7 + len) % 11 {
                    0 => *x = f64::NAN,
                    1 => *x = -0.0,
                    2 if len % 5 == 0 => *x = f64::NEG_INFINITY,
                    _ => {}
                }
            }
            let fold = v.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
            assert_eq!(max_abs(&v).to_bits(), fold.to_bits(), "{v:?}");
        }
        assert_eq!(max_abs(&[f64::NAN; 9]).to_bits(), 0.0f64.to_bits());
    }

    /// The shapes compiled with literal sizes ([`small_shapes!`]) compute exactly what the
    /// run-time-sized kernel computes: same factors, same solution, bit for bit.
    #[test]
    fn specialised_shapes_match_the_generic_kernel_bitwise() {
        for &(n, na, m) in &[(5usize, 2usize, 7usize), (7, 3, 4), (4, 1, 3), (8, 8, 2)] {
            let mut st = 7u64 + n as u64;
            let mut abd = Abd::default();
            abd.resize(n, na, m);
            for v in abd.left_rows_mut().chunks_mut(2 * n) {
                for (c, x) in v.iter_mut().enumerate() {
                    *x = if c < n { lcg(&mut st) } else { 0.0 };
                }
            }
            for i in 0..m {
                abd.interval_rows_mut(i).fill_with(|| lcg(&mut st));
            }
            abd.right_rows_mut().fill_with(|| lcg(&mut st));
            let b: Vec<f64> = (0..n * (m + 1)).map(|_| lcg(&mut st)).collect();
            let mut generic = abd.clone();
            // Opaque sizes: the compiler cannot fold them into literals.
            let (gn, gna) = (std::hint::black_box(n), std::hint::black_box(na));
            generic.factor_with(gn, gna).unwrap();
            abd.factor().unwrap();
            assert_eq!(abd.w, generic.w, "factors, n={n} na={na}");
            assert_eq!(abd.fin, generic.fin, "final block, n={n} na={na}");
            let (mut x, mut xg) = (b.clone(), b);
            abd.solve(&mut x);
            generic.solve_with(&mut xg, gn, gna);
            assert_eq!(x, xg, "solution, n={n} na={na}");
        }
    }

    #[test]
    fn detects_singular() {
        let (n, na, m) = (2, 1, 2);
        let mut abd = Abd::default();
        abd.resize(n, na, m);
        abd.left_rows_mut().fill(0.0);
        for i in 0..m {
            let b = abd.interval_rows_mut(i);
            b.copy_from_slice(&[-1.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 1.0]);
        }
        abd.right_rows_mut().copy_from_slice(&[1.0, 0.0]);
        assert_eq!(abd.factor(), Err(Singular));
    }
}
