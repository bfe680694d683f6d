//! The geometry's views of the model's obstacles: the model's [`Quadric`] is the one
//! description of an obstacle (centre, semi-axes, rotation, cylinder or not), and the
//! geometry's types are derived from it here (the geometry knows nothing of the model).
use crate::geometry::roadmap3d::Obstacle3;
use crate::geometry::Ellipse;
use crate::model::obstacle::Quadric;

/// The horizontal cross-section of an obstacle (in 2D: the obstacle itself).
impl From<&Quadric> for Ellipse {
    fn from(q: &Quadric) -> Self {
        Ellipse::new(
            [q.center[0], q.center[1]],
            [q.semi_axes[0], q.semi_axes[1]],
            q.rotation,
        )
    }
}

/// A 3D obstacle (ellipsoid or vertical cylinder) of the roadmap.
impl From<&Quadric> for Obstacle3 {
    fn from(q: &Quadric) -> Self {
        Obstacle3 {
            center: q.center.into(),
            semi_axes: q.semi_axes,
            rotation: q.rotation,
            cylinder: q.cylinder,
        }
    }
}
