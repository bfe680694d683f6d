//! Linear axes, "nice" ticks, and the frame, grid and labels of a panel.
use std::fmt::Write;

use super::super::{fmt_fixed, xml_escape};
use super::doc::{px, Doc};

/// A linear axis: data interval `[lo, hi]` onto pixels `[p0, p1]` (`p0 > p1` for vertical axes).
#[derive(Clone, Copy, Debug)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) p0: f64,
    pub(super) p1: f64,
}

impl Axis {
    /// Pixel of the data value `v`.
    pub(super) fn map(&self, v: f64) -> f64 {
        self.p0 + (v - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0)
    }
    /// Pixels per data unit (absolute).
    pub(super) fn scale(&self) -> f64 {
        ((self.p1 - self.p0) / (self.hi - self.lo)).abs()
    }
}

/// "Nice" ticks (1, 2, 5 × 10^k) covering `[lo, hi]`, and the decimals to print them with.
pub(super) fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, usize) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 2);
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let decimals = (-(step.log10().floor())).max(0.0) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let ticks = (first..=last).map(|i| i as f64 * step).collect();
    (ticks, decimals.min(12))
}

/// Padded data range; a degenerate range is widened around its centre.
pub(super) fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if !(span.is_finite()) || span <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let w = (lo.abs() * 0.1).max(1.0);
        return (lo - w, hi + w);
    }
    (lo - frac * span, hi + frac * span)
}

impl Doc {
    /// Frame, grid, ticks, tick labels and axis labels of a panel; opens a clip group that the
    /// caller closes with `</g>`.
    pub(super) fn panel(
        &mut self,
        id: &str,
        xa: &Axis,
        ya: &Axis,
        labels: (&str, &str),
        title: &str,
    ) {
        let (x0, x1) = (xa.p0.min(xa.p1), xa.p0.max(xa.p1));
        let (y0, y1) = (ya.p0.min(ya.p1), ya.p0.max(ya.p1));
        self.text(x0, y0 - 8.0, "paneltitle", "start", title);
        let (xt, xd) = nice_ticks(xa.lo, xa.hi, 6);
        for v in &xt {
            let p = xa.map(*v);
            self.line(p, y0, p, y1, "grid");
            self.line(p, y1, p, y1 + 5.0, "tick");
            self.text(p, y1 + 18.0, "ticklabel", "middle", &fmt_fixed(*v, xd));
        }
        let (yt, yd) = nice_ticks(ya.lo, ya.hi, 6);
        for v in &yt {
            let p = ya.map(*v);
            self.line(x0, p, x1, p, "grid");
            self.line(x0 - 5.0, p, x0, p, "tick");
            self.text(x0 - 8.0, p + 4.0, "ticklabel", "end", &fmt_fixed(*v, yd));
        }
        self.axis_labels(xa, ya, labels);
        self.open_clip(id, x0, y0, x1, y1);
    }

    /// The panel's frame and its two axis labels (the y label rotated).
    pub(super) fn axis_labels(&mut self, xa: &Axis, ya: &Axis, labels: (&str, &str)) {
        let (x0, x1) = (xa.p0.min(xa.p1), xa.p0.max(xa.p1));
        let (y0, y1) = (ya.p0.min(ya.p1), ya.p0.max(ya.p1));
        let _ = writeln!(
            self.s,
            r#"<rect class="frame" x="{}" y="{}" width="{}" height="{}"/>"#,
            px(x0),
            px(y0),
            px(x1 - x0),
            px(y1 - y0)
        );
        self.text((x0 + x1) / 2.0, y1 + 36.0, "axislabel", "middle", labels.0);
        let (lx, ly) = (x0 - 52.0, (y0 + y1) / 2.0);
        let _ = writeln!(
            self.s,
            r#"<text class="axislabel" x="{}" y="{}" text-anchor="middle" transform="rotate(-90 {} {})">{}</text>"#,
            px(lx),
            px(ly),
            px(lx),
            px(ly),
            xml_escape(labels.1)
        );
    }

    /// Opens a group clipped to the rectangle `(x0, y0)–(x1, y1)`, closed by the caller.
    pub(super) fn open_clip(&mut self, id: &str, x0: f64, y0: f64, x1: f64, y1: f64) {
        let _ = writeln!(
            self.s,
            r#"<clipPath id="clip-{id}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
            px(x0),
            px(y0),
            px(x1 - x0),
            px(y1 - y0)
        );
        let _ = writeln!(self.s, r#"<g clip-path="url(#clip-{id})">"#);
    }
}
