//! Obstacles as the user gives them.
use serde::{Deserialize, Serialize};

use crate::model::obstacle::Quadric;

/// An obstacle as given by the user. `g = ((x−xc)/a)² + ((y−yc)/b)² (+ ((z−zc)/c)²) − 1`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// 2D ellipse; `rotation` (rad) is the counterclockwise angle of the first axis.
    Ellipse {
        /// `[xc, yc]`.
        center: Vec<f64>,
        /// `[a, b]`, along the rotated axes.
        semi_axes: Vec<f64>,
        /// Counterclockwise angle (rad) of the first axis, default 0.
        #[serde(default)]
        rotation: f64,
    },
    /// 3D infinite vertical elliptic cylinder.
    Cylinder {
        /// `[xc, yc]` of its horizontal cross-section.
        center: Vec<f64>,
        /// `[a, b]` of its horizontal cross-section.
        semi_axes: Vec<f64>,
        /// Counterclockwise angle (rad) of the first axis, default 0.
        #[serde(default)]
        rotation: f64,
    },
    /// 3D axis-aligned ellipsoid.
    Ellipsoid {
        /// `[xc, yc, zc]`.
        center: Vec<f64>,
        /// `[a, b, c]` along x, y, z.
        semi_axes: Vec<f64>,
    },
}

impl ObstacleSpec {
    /// `"ellipse"`, `"cylinder"` or `"ellipsoid"`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Ellipse { .. } => "ellipse",
            Self::Cylinder { .. } => "cylinder",
            Self::Ellipsoid { .. } => "ellipsoid",
        }
    }
    /// The space dimension this obstacle lives in.
    pub fn dimension(&self) -> usize {
        match self {
            Self::Ellipse { .. } => 2,
            Self::Cylinder { .. } | Self::Ellipsoid { .. } => 3,
        }
    }
    /// The centre: `[x, y]` (ellipse, cylinder) or `[x, y, z]` (ellipsoid).
    pub fn center(&self) -> &[f64] {
        match self {
            Self::Ellipse { center, .. }
            | Self::Cylinder { center, .. }
            | Self::Ellipsoid { center, .. } => center,
        }
    }
    /// The semi-axes: `[a, b]` (ellipse, cylinder) or `[a, b, c]` (ellipsoid).
    pub fn semi_axes(&self) -> &[f64] {
        match self {
            Self::Ellipse { semi_axes, .. }
            | Self::Cylinder { semi_axes, .. }
            | Self::Ellipsoid { semi_axes, .. } => semi_axes,
        }
    }
    /// Counterclockwise rotation (rad) of the first axis; 0 for an ellipsoid.
    pub fn rotation(&self) -> f64 {
        match self {
            Self::Ellipse { rotation, .. } | Self::Cylinder { rotation, .. } => *rotation,
            Self::Ellipsoid { .. } => 0.0,
        }
    }
    /// `g(p)` of the obstacle at point `p` (of the scenario's dimension); `< 0` inside.
    /// Evaluated by the model's [`Quadric`], the one evaluation of an obstacle (the
    /// validation, the solver and the clearance certificate agree on what is inside).
    pub fn g(&self, p: &[f64]) -> f64 {
        self.quadric().g(p)
    }

    /// The obstacle as the model's [`Quadric`], in the scenario's units. For an obstacle whose
    /// lengths are valid ([`crate::scenario::Scenario::validate`]): it panics on fewer than two
    /// semi-axes or more than three centre coordinates.
    pub fn quadric(&self) -> Quadric {
        let mut center = [0.0; 3];
        center[..self.center().len()].copy_from_slice(self.center());
        let ax = self.semi_axes();
        let semi_axes = [ax[0], ax[1], ax.get(2).copied().unwrap_or(f64::INFINITY)];
        let cylinder = matches!(self, Self::Cylinder { .. });
        Quadric::new(
            self.dimension(),
            center,
            semi_axes,
            self.rotation(),
            cylinder,
        )
    }
}
