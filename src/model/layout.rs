//! Where the components of the UAV BVP's state live: `y = (x_1..x_d, λ_1..λ_d, tf)`,
//! `n = 2d + 1` (see [`super::ocp`]). The one place of the index arithmetic.

/// The layout of a state of the UAV BVP in `dim` space dimensions: position, costate, then
/// the final time as the last (constant) component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateLayout {
    /// Space dimension `d` (2 or 3).
    pub dim: usize,
}

impl StateLayout {
    /// The layout in `dim` space dimensions.
    #[inline(always)]
    pub const fn new(dim: usize) -> Self {
        Self { dim }
    }

    /// The layout of a state of `n = 2d + 1` components.
    #[inline(always)]
    pub const fn of_len(n: usize) -> Self {
        Self { dim: (n - 1) / 2 }
    }

    /// Number of components, `2d + 1`.
    #[inline(always)]
    pub const fn n(self) -> usize {
        2 * self.dim + 1
    }

    /// Index of the first costate component, `d`.
    #[inline(always)]
    pub const fn costate_start(self) -> usize {
        self.dim
    }

    /// Index of `tf`, `2d` (the last component).
    #[inline(always)]
    pub const fn tf_index(self) -> usize {
        2 * self.dim
    }

    /// The position `x = y[..d]`.
    #[inline(always)]
    pub fn pos(self, y: &[f64]) -> &[f64] {
        &y[..self.dim]
    }

    /// The costate `λ = y[d..2d]`.
    #[inline(always)]
    pub fn costate(self, y: &[f64]) -> &[f64] {
        &y[self.dim..2 * self.dim]
    }

    /// The final time `tf = y[2d]`.
    #[inline(always)]
    pub fn tf(self, y: &[f64]) -> f64 {
        y[2 * self.dim]
    }

    /// The position, writable.
    #[inline(always)]
    pub fn pos_mut(self, y: &mut [f64]) -> &mut [f64] {
        &mut y[..self.dim]
    }

    /// The costate, writable.
    #[inline(always)]
    pub fn costate_mut(self, y: &mut [f64]) -> &mut [f64] {
        &mut y[self.dim..2 * self.dim]
    }

    /// Sets the final time.
    #[inline(always)]
    pub fn set_tf(self, y: &mut [f64], tf: f64) {
        y[2 * self.dim] = tf;
    }

    /// `(x, λ, tf)` of a state.
    #[inline(always)]
    pub fn split(self, y: &[f64]) -> (&[f64], &[f64], f64) {
        (self.pos(y), self.costate(y), self.tf(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_are_position_costate_then_tf() {
        for d in [2, 3] {
            let l = StateLayout::new(d);
            assert_eq!(StateLayout::of_len(l.n()), l);
            let y: Vec<f64> = (0..l.n()).map(|i| i as f64).collect();
            let (x, lam, tf) = l.split(&y);
            assert_eq!(x, &y[..d]);
            assert_eq!(lam, &y[d..2 * d]);
            assert_eq!(tf, y[l.n() - 1]);
            assert_eq!(l.tf_index(), l.n() - 1);
            assert_eq!(l.costate_start(), d);
        }
    }
}
