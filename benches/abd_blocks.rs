//! The ABD factor + solve of `uavplan::bvp::abd` (row-major blocks, kernels compiled per
//! `(n, n_a)` by `small_shapes!`) against the same staircase elimination written with
//! nalgebra's static matrices (`SMatrix<f64, R, C>` per stage, const generics for `n` and
//! `n_a`, column-major, `swap_rows` / `axpy` / `gemv` / fixed views, `lu()` for the final
//! block), on the product's shapes: 2D `n = 5, n_a = 2`, 3D `n = 7, n_a = 3`
//! (`StateLayout::n() = 2d + 1`, `left_bc_count() = d`).
//!
//! Both solve one random, well-conditioned ABD system (a MIRK-like discretisation of
//! `y' = J(s) y` with near-identity boundary rows, so that row swaps do happen); the bench
//! checks that the solutions agree (relative difference ≤ 1e-12) before timing. Each round
//! times both implementations back to back (order alternating), each call on its own, the
//! copy of the matrix and right-hand side before it untimed; the figures are medians of the
//! single calls of all rounds, the `b/a range` that of the per-round medians. Figures and the
//! decision: `docs/benchmarks.md` ("ABD blocks").
//!
//! `cargo bench --bench abd_blocks [-- ROUNDS]`; instruction counts of 10 calls of one
//! implementation: `valgrind --tool=callgrind --toggle-collect='*once_*' BENCH_BINARY count
//! 2d|3d M a|b`.
use std::hint::black_box;
use std::time::Instant;

use nalgebra::{Const, DimMin, SMatrix, SVector, SVectorView, SVectorViewMut, LU};
use uavplan::bvp::abd::Abd;

/// Same threshold as the product's.
const PIVOT_TOL: f64 = 1e-13;

/// Tiny deterministic generator, uniform in `[-1, 1)`.
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// One ABD system, row-major as the product's assembly writes it.
struct System {
    n: usize,
    na: usize,
    m: usize,
    /// `Ba`, `n_a × n`.
    left: Vec<f64>,
    /// `[A_i | C_i]`, `m` blocks of `n × 2n`.
    blocks: Vec<f64>,
    /// `Bb`, `n_b × n`.
    right: Vec<f64>,
    /// Right-hand side in residual ordering, `n (m + 1)`.
    rhs: Vec<f64>,
}

impl System {
    /// `A_i = −I − h/2 J_i`, `C_i = I − h/2 J_i'` with `J` entries in `[-4, 4]` and `h = 1/m`
    /// (bounded propagators, as a collocation Jacobian); `Ba ≈ [I 0]`, `Bb ≈ [0 I]` with
    /// ±0.2 noise, so that carry rows compete with interval rows for the pivot.
    fn random(n: usize, na: usize, m: usize, seed: u64) -> Self {
        let mut st = seed;
        let h = 1.0 / m as f64;
        let nb = n - na;
        let mut left = vec![0.0; na * n];
        for r in 0..na {
            for c in 0..n {
                left[r * n + c] = f64::from(u8::from(r == c)) + 0.2 * lcg(&mut st);
            }
        }
        let mut blocks = vec![0.0; m * n * 2 * n];
        for i in 0..m {
            for r in 0..n {
                for c in 0..2 * n {
                    let id = if c == r {
                        -1.0
                    } else if c == n + r {
                        1.0
                    } else {
                        0.0
                    };
                    blocks[(i * n + r) * 2 * n + c] = id - 0.5 * h * (4.0 * lcg(&mut st));
                }
            }
        }
        let mut right = vec![0.0; nb * n];
        for r in 0..nb {
            for c in 0..n {
                right[r * n + c] = f64::from(u8::from(c == na + r)) + 0.2 * lcg(&mut st);
            }
        }
        let rhs = (0..n * (m + 1)).map(|_| lcg(&mut st)).collect();
        Self {
            n,
            na,
            m,
            left,
            blocks,
            right,
            rhs,
        }
    }

    /// `max |M x − b| / max |b|`.
    fn residual(&self, x: &[f64]) -> f64 {
        let (n, na, m) = (self.n, self.na, self.m);
        let dot = |row: &[f64], y: &[f64]| row.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
        let mut worst = 0.0f64;
        for r in 0..na {
            let s = dot(&self.left[r * n..(r + 1) * n], &x[..n]);
            worst = worst.max((s - self.rhs[r]).abs());
        }
        for i in 0..m {
            for r in 0..n {
                let row = &self.blocks[(i * n + r) * 2 * n..(i * n + r + 1) * 2 * n];
                let s = dot(row, &x[i * n..(i + 2) * n]);
                worst = worst.max((s - self.rhs[na + i * n + r]).abs());
            }
        }
        for r in 0..n - na {
            let s = dot(&self.right[r * n..(r + 1) * n], &x[m * n..]);
            worst = worst.max((s - self.rhs[na + m * n + r]).abs());
        }
        worst / self.rhs.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    }
}

/// (a) The product: writes the system through `Abd`'s public API.
fn fill_product(abd: &mut Abd, s: &System) {
    let n = s.n;
    for (dst, src) in abd
        .left_rows_mut()
        .chunks_exact_mut(2 * n)
        .zip(s.left.chunks_exact(n))
    {
        dst[..n].copy_from_slice(src);
        dst[n..].fill(0.0);
    }
    for i in 0..s.m {
        abd.interval_rows_mut(i)
            .copy_from_slice(&s.blocks[i * n * 2 * n..(i + 1) * n * 2 * n]);
    }
    abd.right_rows_mut().copy_from_slice(&s.right);
}

/// The matrix was numerically singular.
#[derive(Debug)]
struct Singular;

/// (b) The staircase LU of `uavplan::bvp::abd` with nalgebra static matrices: stage `i` is the
/// dense `R × C2 = (n_a + n) × 2n` block `W_i` (column-major), eliminated on its first `N`
/// columns with row partial pivoting (row swaps on columns `k..` only, as the product does),
/// its last `n_a` rows carried into `W_{i+1}`; the final `N × N` block by nalgebra's `lu()`.
/// `R = NA + N` and `C2 = 2 N` are separate parameters (stable Rust has no `{NA + N}`).
struct NalgebraAbd<const N: usize, const NA: usize, const R: usize, const C2: usize>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    m: usize,
    w: Vec<SMatrix<f64, R, C2>>,
    piv: Vec<[usize; N]>,
    /// Reciprocals of the `U` diagonals per stage (the product keeps them too).
    dinv: Vec<SVector<f64, N>>,
    /// Final block `[carry_m ; Bb]`.
    fin: SMatrix<f64, N, N>,
    lu: Option<LU<f64, Const<N>, Const<N>>>,
}

impl<const N: usize, const NA: usize, const R: usize, const C2: usize> NalgebraAbd<N, NA, R, C2>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    fn new(m: usize) -> Self {
        assert!(R == NA + N && C2 == 2 * N, "R = NA + N, C2 = 2N");
        Self {
            m,
            w: vec![SMatrix::zeros(); m],
            piv: vec![[0; N]; m],
            dinv: vec![SVector::zeros(); m],
            fin: SMatrix::zeros(),
            lu: None,
        }
    }

    fn fill(&mut self, s: &System) {
        assert_eq!((s.n, s.na, s.m), (N, NA, self.m));
        let w0 = &mut self.w[0];
        for r in 0..NA {
            for c in 0..N {
                w0[(r, c)] = s.left[r * N + c];
            }
        }
        w0.fixed_view_mut::<NA, N>(0, N).fill(0.0);
        for (i, wi) in self.w.iter_mut().enumerate() {
            let blk = &s.blocks[i * N * C2..(i + 1) * N * C2];
            for r in 0..N {
                for c in 0..C2 {
                    wi[(NA + r, c)] = blk[r * C2 + c];
                }
            }
        }
        for r in 0..N - NA {
            for c in 0..N {
                self.fin[(NA + r, c)] = s.right[r * N + c];
            }
        }
    }

    fn factor(&mut self) -> Result<(), Singular> {
        let m = self.m;
        for i in 0..m {
            let (head, tail) = self.w.split_at_mut(i + 1);
            let wb = &mut head[i];
            // The scale as (a) computes it, on the contiguous storage: nalgebra's `amax()`
            // (its strided matrix iterator) makes (b) about 20 % slower.
            let scale = wb.as_slice().iter().fold(0.0f64, |a, &v| a.max(v.abs()));
            if !scale.is_finite() || scale == 0.0 {
                return Err(Singular);
            }
            eliminate(wb, N, &mut self.piv[i], PIVOT_TOL * scale)?;
            self.dinv[i] = wb.fixed_view::<N, N>(0, 0).diagonal().map(f64::recip);
            // Carry: rows N..R, columns N..2N → the next stage's rows 0..NA, columns 0..N.
            let carry = wb.fixed_view::<NA, N>(N, N);
            if let Some(next) = tail.first_mut() {
                next.fixed_view_mut::<NA, N>(0, 0).copy_from(&carry);
                next.fixed_view_mut::<NA, N>(0, N).fill(0.0);
            } else {
                self.fin.fixed_view_mut::<NA, N>(0, 0).copy_from(&carry);
            }
        }
        if m == 0 {
            return Err(Singular);
        }
        let scale = self
            .fin
            .as_slice()
            .iter()
            .fold(0.0f64, |a, &v| a.max(v.abs()));
        if !scale.is_finite() || scale == 0.0 {
            return Err(Singular);
        }
        // Partial pivoting: the pivot of column k is U's diagonal entry k.
        let lu = self.fin.lu();
        let tiny = PIVOT_TOL * scale;
        if lu
            .u()
            .diagonal()
            .iter()
            .any(|d| d.is_nan() || d.abs() <= tiny)
        {
            return Err(Singular);
        }
        self.lu = Some(lu);
        Ok(())
    }

    fn solve(&self, b: &mut [f64]) {
        let (m, n) = (self.m, N);
        // Forward elimination: the multipliers of stage i are column k of W_i below row k.
        for (i, (wb, piv)) in self.w.iter().zip(&self.piv).enumerate() {
            let mut v = SVectorViewMut::<f64, R>::from_slice(&mut b[i * n..i * n + R]);
            for (k, &p) in piv.iter().enumerate() {
                v.swap_rows(k, p);
                let vk = v[k];
                if vk != 0.0 {
                    v.rows_range_mut(k + 1..)
                        .axpy(-vk, &wb.column(k).rows_range(k + 1..), 1.0);
                }
            }
        }
        {
            let mut v = SVectorViewMut::<f64, N>::from_slice(&mut b[m * n..m * n + N]);
            self.lu.as_ref().expect("factorised").solve_mut(&mut v);
        }
        // Back substitution: U_i x_i = z_i − V_i x_{i+1}.
        for (i, (wb, dinv)) in self.w.iter().zip(&self.dinv).enumerate().rev() {
            let (lo, hi) = b.split_at_mut((i + 1) * n);
            let mut xi = SVectorViewMut::<f64, N>::from_slice(&mut lo[i * n..]);
            let xn = SVectorView::<f64, N>::from_slice(&hi[..n]);
            xi.gemv(-1.0, &wb.fixed_view::<N, N>(0, N), &xn, 1.0);
            for k in (0..N).rev() {
                let xk = xi[k] * dinv[k];
                xi[k] = xk;
                xi.rows_range_mut(..k)
                    .axpy(-xk, &wb.column(k).rows_range(..k), 1.0);
            }
        }
    }
}

/// Eliminate the first `ne` columns of `a` with row partial pivoting (LINPACK style: the
/// multipliers below the diagonal, row swaps on columns `k..` only); the rank-1 update as
/// nalgebra's own LU does it (an `axpy` per column of the trailing block).
#[inline(always)]
fn eliminate<const R: usize, const C: usize>(
    a: &mut SMatrix<f64, R, C>,
    ne: usize,
    piv: &mut [usize],
    tiny: f64,
) -> Result<(), Singular> {
    for k in 0..ne {
        let p = k + a.view_range(k.., k).iamax();
        let best = a[(p, k)].abs();
        if best.is_nan() || best <= tiny {
            return Err(Singular);
        }
        piv[k] = p;
        if p != k {
            a.columns_range_mut(k..).swap_rows(k, p);
        }
        let mut sub = a.view_range_mut(k.., k..);
        let (mut col, mut rest) = sub.columns_range_pair_mut(0, 1..);
        let inv = 1.0 / col[0];
        let mut l = col.rows_range_mut(1..);
        l *= inv;
        let (prow, mut below) = rest.rows_range_pair_mut(0, 1..);
        for c in 0..prow.ncols() {
            below.column_mut(c).axpy(-prow[c], &l, 1.0);
        }
    }
    Ok(())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Nanoseconds of (factor, solve) of each of `reps` calls (the copies before them untimed).
fn time_product(abd: &mut Abd, s: &System, x: &mut [f64], reps: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(reps);
    for _ in 0..reps {
        fill_product(abd, s);
        x.copy_from_slice(&s.rhs);
        let t0 = Instant::now();
        black_box(&mut *abd).factor().expect("regular");
        let t1 = Instant::now();
        black_box(&*abd).solve(black_box(&mut *x));
        let t2 = Instant::now();
        out.push(((t1 - t0).as_nanos() as f64, (t2 - t1).as_nanos() as f64));
    }
    out
}

/// [`time_product`] for (b).
fn time_nalgebra<const N: usize, const NA: usize, const R: usize, const C2: usize>(
    nal: &mut NalgebraAbd<N, NA, R, C2>,
    s: &System,
    x: &mut [f64],
    reps: usize,
) -> Vec<(f64, f64)>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut out = Vec::with_capacity(reps);
    for _ in 0..reps {
        nal.fill(s);
        x.copy_from_slice(&s.rhs);
        let t0 = Instant::now();
        black_box(&mut *nal).factor().expect("regular");
        let t1 = Instant::now();
        black_box(&*nal).solve(black_box(&mut *x));
        let t2 = Instant::now();
        out.push(((t1 - t0).as_nanos() as f64, (t2 - t1).as_nanos() as f64));
    }
    out
}

/// Median of one component of per-call figures.
fn median_of(v: &[(f64, f64)], g: impl Fn(&(f64, f64)) -> f64) -> f64 {
    median(&mut v.iter().map(g).collect::<Vec<_>>())
}

fn case<const N: usize, const NA: usize, const R: usize, const C2: usize>(
    label: &str,
    m: usize,
    rounds: usize,
) where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let s = System::random(N, NA, m, 0x5eed + (N * 1000 + m) as u64);
    let mut abd = Abd::default();
    abd.resize(N, NA, m);
    let mut nal = NalgebraAbd::<N, NA, R, C2>::new(m);

    // Same solution (and a well-conditioned system) before anything is timed.
    let mut xa = s.rhs.clone();
    fill_product(&mut abd, &s);
    abd.factor().expect("regular");
    abd.solve(&mut xa);
    let mut xb = s.rhs.clone();
    nal.fill(&s);
    nal.factor().expect("regular");
    nal.solve(&mut xb);
    let scale = xa.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let diff = xa
        .iter()
        .zip(&xb)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()))
        / scale;
    let res = s.residual(&xa);
    assert!(res <= 1e-12, "{label} m={m}: residual {res:e}");
    assert!(diff <= 1e-12, "{label} m={m}: relative difference {diff:e}");
    let swaps = nal
        .piv
        .iter()
        .flat_map(|p| p.iter().enumerate())
        .filter(|&(k, &p)| p != k)
        .count();

    // About 15 ms per implementation and round; a warm-up of both first.
    let warm = time_product(&mut abd, &s, &mut xa, 20);
    let per = median_of(&warm, |p| p.0 + p.1).max(1.0);
    let reps = ((15e6 / per) as usize).max(20);
    time_nalgebra(&mut nal, &s, &mut xb, reps / 4 + 1);

    // Rounds alternate which implementation goes first. Medians of the single calls (a
    // call preempted by another process is an outlier there, not a shift).
    let (mut all_a, mut all_b, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    let both = |p: &(f64, f64)| p.0 + p.1;
    for round in 0..rounds {
        let (ra, rb) = if round % 2 == 0 {
            let ra = time_product(&mut abd, &s, &mut xa, reps);
            (ra, time_nalgebra(&mut nal, &s, &mut xb, reps))
        } else {
            let rb = time_nalgebra(&mut nal, &s, &mut xb, reps);
            (time_product(&mut abd, &s, &mut xa, reps), rb)
        };
        ratios.push(median_of(&rb, both) / median_of(&ra, both));
        all_a.extend(ra);
        all_b.extend(rb);
    }
    let (ta, tb) = (median_of(&all_a, both), median_of(&all_b, both));
    let (fa, fb) = (median_of(&all_a, |p| p.0), median_of(&all_b, |p| p.0));
    let (sa, sb) = (median_of(&all_a, |p| p.1), median_of(&all_b, |p| p.1));
    ratios.sort_by(f64::total_cmp);
    println!(
        "{label:<12} {m:>4} {ta:>9.0} {tb:>9.0} {:>7.3} {:>6.3}–{:<6.3} {fa:>9.0} {fb:>9.0} {sa:>8.0} {sb:>8.0} {swaps:>6} {diff:>9.1e}",
        tb / ta,
        ratios[0],
        ratios[ratios.len() - 1],
    );
}

/// One factor + solve of (a), a symbol of its own for `callgrind --toggle-collect`.
#[inline(never)]
fn once_product(abd: &mut Abd, x: &mut [f64]) {
    abd.factor().expect("regular");
    abd.solve(x);
}

/// One factor + solve of (b), as [`once_product`].
#[inline(never)]
fn once_nalgebra<const N: usize, const NA: usize, const R: usize, const C2: usize>(
    nal: &mut NalgebraAbd<N, NA, R, C2>,
    x: &mut [f64],
) where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    nal.factor().expect("regular");
    nal.solve(x);
}

/// `count M a|b`: 10 factor + solve calls of one implementation, nothing else of interest,
/// for instruction counts: `valgrind --tool=callgrind --toggle-collect='*once_*' …`.
fn count<const N: usize, const NA: usize, const R: usize, const C2: usize>(m: usize, which: &str)
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let s = System::random(N, NA, m, 0x5eed + (N * 1000 + m) as u64);
    let mut x = s.rhs.clone();
    let mut abd = Abd::default();
    abd.resize(N, NA, m);
    let mut nal = NalgebraAbd::<N, NA, R, C2>::new(m);
    for _ in 0..10 {
        x.copy_from_slice(&s.rhs);
        if which == "a" {
            fill_product(&mut abd, &s);
            once_product(black_box(&mut abd), black_box(&mut x));
        } else {
            nal.fill(&s);
            once_nalgebra(black_box(&mut nal), black_box(&mut x));
        }
    }
    println!("{} n={N} m={m}: x[0] = {}", which, x[0]);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [c, shape, m, which, ..] = &args[..] {
        if c == "count" {
            let m = m.parse().expect("m");
            match shape.as_str() {
                "2d" => count::<5, 2, 7, 10>(m, which),
                _ => count::<7, 3, 10, 14>(m, which),
            }
            return;
        }
    }
    let rounds = args
        .iter()
        .find_map(|a| a.parse::<usize>().ok())
        .unwrap_or(15);
    println!(
        "ns per call, medians over {rounds} rounds; (a) uavplan::bvp::abd::Abd, (b) nalgebra \
         static blocks; b/a range: the ratio of each round's medians, lowest–highest"
    );
    println!(
        "{:<12} {:>4} {:>9} {:>9} {:>7} {:>13} {:>9} {:>9} {:>8} {:>8} {:>6} {:>9}",
        "shape",
        "m",
        "(a) f+s",
        "(b) f+s",
        "b/a",
        "b/a range",
        "(a) fact",
        "(b) fact",
        "(a) sol",
        "(b) sol",
        "swaps",
        "rel diff"
    );
    for m in [80, 160, 320] {
        case::<5, 2, 7, 10>("2D n=5 na=2", m, rounds);
    }
    for m in [80, 160, 320] {
        case::<7, 3, 10, 14>("3D n=7 na=3", m, rounds);
    }
}
