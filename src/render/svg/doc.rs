//! The SVG document being written and its drawing primitives (lines, text, polylines,
//! polygons), with fixed number formatting so the output is deterministic.
use std::fmt::Write;

use super::super::{fmt_fixed, xml_escape};

/// A pixel coordinate as written in the document (two decimals).
pub(super) fn px(v: f64) -> String {
    fmt_fixed(v, 2)
}

/// The document text; panels append to it in order.
pub(super) struct Doc {
    pub(super) s: String,
}

impl Doc {
    /// `<line>` of class `class` from `(x1, y1)` to `(x2, y2)`.
    pub(super) fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, class: &str) {
        let _ = writeln!(
            self.s,
            r#"<line class="{class}" x1="{}" y1="{}" x2="{}" y2="{}"/>"#,
            px(x1),
            px(y1),
            px(x2),
            px(y2)
        );
    }
    /// `<text>` at `(x, y)`, XML-escaped.
    pub(super) fn text(&mut self, x: f64, y: f64, class: &str, anchor: &str, text: &str) {
        let _ = writeln!(
            self.s,
            r#"<text class="{class}" x="{}" y="{}" text-anchor="{anchor}">{}</text>"#,
            px(x),
            px(y),
            xml_escape(text)
        );
    }
    /// `<polyline>` through `pts` (pixels) with the given attributes.
    pub(super) fn polyline(&mut self, pts: &[(f64, f64)], attrs: &str) {
        let mut p = String::new();
        for (i, (x, y)) in pts.iter().enumerate() {
            if i > 0 {
                p.push(' ');
            }
            let _ = write!(p, "{},{}", px(*x), px(*y));
        }
        let _ = writeln!(self.s, r#"<polyline {attrs} points="{p}"/>"#);
    }
    /// `<polygon>` through `pts` (pixels) with the given attributes.
    pub(super) fn polygon(&mut self, pts: &[(f64, f64)], attrs: &str) {
        let mut p = String::new();
        for (i, (x, y)) in pts.iter().enumerate() {
            if i > 0 {
                p.push(' ');
            }
            let _ = write!(p, "{},{}", px(*x), px(*y));
        }
        let _ = writeln!(self.s, r#"<polygon {attrs} points="{p}"/>"#);
    }
}
