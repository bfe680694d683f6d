//! Polylines in 2D and 3D: cumulative length, linear interpolation and resampling at equal
//! arc-length spacing (the seeds of the optimal-control solver are sampled this way).
use nalgebra::SVector;

/// `a + t (b − a)` (not nalgebra's `lerp`, `a (1 − t) + b t`, which rounds differently).
#[inline]
pub(crate) fn lerp<const D: usize>(
    a: SVector<f64, D>,
    b: SVector<f64, D>,
    t: f64,
) -> SVector<f64, D> {
    a + (b - a) * t
}

/// Cumulative length at each vertex, `len` measuring each piece.
pub(crate) fn cumulative<const D: usize>(
    pts: &[SVector<f64, D>],
    len: impl Fn(SVector<f64, D>) -> f64,
) -> Vec<f64> {
    let mut c = Vec::with_capacity(pts.len());
    let mut s = 0.0;
    c.push(0.0);
    for w in pts.windows(2) {
        s += len(w[1] - w[0]);
        c.push(s);
    }
    c
}

/// A station of [`resample`]: the point and the polyline piece whose direction it takes.
pub(crate) struct Station<const D: usize> {
    /// The point, at arc length `s_i = i·L/(m−1)`.
    pub point: SVector<f64, D>,
    /// The first non-degenerate piece at or after the one containing the point, else the
    /// last before it; `None` if every piece has length 0 (or there is one vertex).
    pub piece: Option<usize>,
}

/// `m` stations equally spaced by arc length along the polyline `pts` with cumulative
/// lengths `cum` (first = start, last = goal; `m = 1`: the start only; `m = 0`: empty).
pub(crate) fn resample<const D: usize>(
    pts: &[SVector<f64, D>],
    cum: &[f64],
    m: usize,
) -> Vec<Station<D>> {
    if m == 0 || pts.is_empty() {
        return Vec::new();
    }
    let n = pts.len();
    let total = cum[n - 1];
    let piece = |k: usize| {
        (k..n.saturating_sub(1))
            .chain((0..k.min(n.saturating_sub(1))).rev())
            .find(|&i| cum[i + 1] > cum[i])
    };
    let mut out = Vec::with_capacity(m);
    let mut k = 0;
    for i in 0..m {
        if n == 1 {
            out.push(Station {
                point: pts[0],
                piece: None,
            });
            continue;
        }
        let s = if m == 1 {
            0.0
        } else {
            total * i as f64 / (m - 1) as f64
        };
        while k + 2 < n && cum[k + 1] <= s {
            k += 1;
        }
        let seg = cum[k + 1] - cum[k];
        let lam = if seg > 0.0 {
            ((s - cum[k]) / seg).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(Station {
            point: lerp(pts[k], pts[k + 1], lam),
            piece: piece(k),
        });
    }
    out
}
