//! The scenario's `wind`: a uniform wind (as a velocity, or as weather reports give it: speed
//! and the direction it blows from) or a gridded horizontal field, and its validation.
//!
//! ```json
//! {"velocity": [3, -1]}
//! {"speed": 5, "from_deg": 270}
//! {"grid": {"origin": [0, 0], "spacing": [500, 500], "u": [[1, 2], [1, 2]], "v": [[0, 0], [0, 0]]}}
//! ```
//!
//! Velocities are in scenario units per time unit (`frame: wgs84`: east/north(/up) m/s); a
//! grid's nodes are at `(x0 + i·dx, y0 + j·dy)`, `u[j][i]` the x (east) and `v[j][i]` the y
//! (north) component (`frame: wgs84`: origin and spacing in lon/lat degrees).
use serde::{Deserialize, Serialize};

use super::ScenarioError;
use crate::model::frame::Frame;
use crate::model::wind::{GridInput, WindField};

/// Largest number of nodes of a wind grid.
pub const MAX_WIND_NODES: usize = 250_000;

/// The `wind` of a scenario: exactly one of `velocity`, `speed` + `from_deg`, `grid`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Uniform wind velocity `[wx, wy]` (2D) or `[wx, wy, wz]` (3D).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Uniform wind speed (with `from_deg`), ≥ 0 and below the airspeed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Direction the wind blows from, degrees clockwise from north (y): 270 is a west wind,
    /// blowing towards +x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_deg: Option<f64>,
    /// A gridded horizontal field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<WindGrid>,
}

/// A regular grid of horizontal wind vectors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindGrid {
    /// Position of node `(0, 0)`, `[x0, y0]` (`wgs84`: `[lon, lat]`).
    pub origin: Vec<f64>,
    /// Node spacing `[dx, dy]`, both > 0 (`wgs84`: degrees of longitude and latitude).
    pub spacing: Vec<f64>,
    /// x (east) components, `u[j][i]` at `(x0 + i·dx, y0 + j·dy)`: `ny` rows of `nx` ≥ 2.
    pub u: Vec<Vec<f64>>,
    /// y (north) components, the same shape as `u`.
    pub v: Vec<Vec<f64>>,
}

/// A wind form that is given, resolved: uniform velocity, or the grid.
#[derive(Clone, Copy, Debug)]
pub enum WindForm<'a> {
    /// The same velocity everywhere (3 components, the unused ones 0).
    Uniform([f64; 3]),
    /// A gridded horizontal field.
    Grid(&'a WindGrid),
}

impl WindSpec {
    /// The form given (after [`WindSpec::validate`]): a uniform velocity (from `velocity` or
    /// `speed` + `from_deg`) or the grid.
    pub fn form(&self) -> WindForm<'_> {
        if let Some(g) = &self.grid {
            return WindForm::Grid(g);
        }
        let mut w = [0.0; 3];
        if let Some(v) = &self.velocity {
            w[..v.len().min(3)].copy_from_slice(&v[..v.len().min(3)]);
        } else if let (Some(s), Some(d)) = (self.speed, self.from_deg) {
            let r = d.to_radians();
            w[0] = -s * r.sin();
            w[1] = -s * r.cos();
        }
        WindForm::Uniform(w)
    }

    /// The model's field in `frame` (`None` for a zero uniform wind: that is still air).
    pub fn field(&self, frame: &Frame) -> Option<WindField> {
        match self.form() {
            WindForm::Uniform(w) if w == [0.0; 3] => None,
            WindForm::Uniform(w) => Some(WindField::uniform(w, frame)),
            WindForm::Grid(g) => {
                let (u, v): (Vec<f64>, Vec<f64>) = (g.u.concat(), g.v.concat());
                Some(WindField::grid(&g.input(&u, &v), frame))
            }
        }
    }

    /// Check the wind of a scenario of dimension `dim`, airspeed `airspeed`, whose start and
    /// goal are `ends` (local frame); every error names its field under `wind`.
    pub fn validate(
        &self,
        dim: usize,
        airspeed: f64,
        ends: [&[f64]; 2],
    ) -> Result<(), ScenarioError> {
        let given = [
            self.velocity.is_some(),
            self.speed.is_some() || self.from_deg.is_some(),
            self.grid.is_some(),
        ];
        match given.iter().filter(|g| **g).count() {
            0 => Err(ScenarioError::new(
                "wind",
                "give one of velocity, speed with from_deg, or grid",
            )),
            1 => {
                if let Some(v) = &self.velocity {
                    check_velocity(v, dim, airspeed)
                } else if let Some(g) = &self.grid {
                    g.validate(airspeed, ends)
                } else {
                    self.check_speed_from(airspeed)
                }
            }
            _ => Err(ScenarioError::new(
                "wind",
                "the wind is given in more than one form: give only one of velocity, \
                 speed with from_deg, or grid",
            )),
        }
    }

    fn check_speed_from(&self, airspeed: f64) -> Result<(), ScenarioError> {
        let Some(s) = self.speed else {
            return Err(ScenarioError::new(
                "wind.speed",
                "from_deg needs the wind speed",
            ));
        };
        let Some(d) = self.from_deg else {
            return Err(ScenarioError::new(
                "wind.from_deg",
                "the wind speed needs the direction it blows from (degrees clockwise from north)",
            ));
        };
        if !s.is_finite() || s < 0.0 {
            return Err(ScenarioError::new(
                "wind.speed",
                format!("must be a finite number ≥ 0, got {s}"),
            ));
        }
        if !d.is_finite() {
            return Err(ScenarioError::new(
                "wind.from_deg",
                format!("must be finite, got {d}"),
            ));
        }
        below_airspeed("wind.speed", s, airspeed)
    }
}

/// A uniform velocity: `dim` finite components, slower than the airspeed.
fn check_velocity(v: &[f64], dim: usize, airspeed: f64) -> Result<(), ScenarioError> {
    if v.len() != dim {
        return Err(ScenarioError::new(
            "wind.velocity",
            format!(
                "must have {dim} components (the scenario's dimension), got {}",
                v.len()
            ),
        ));
    }
    finite_all("wind.velocity", v)?;
    below_airspeed(
        "wind.velocity",
        v.iter().map(|c| c * c).sum::<f64>().sqrt(),
        airspeed,
    )
}

fn finite_all(field: &str, v: &[f64]) -> Result<(), ScenarioError> {
    match v.iter().position(|c| !c.is_finite()) {
        Some(k) => Err(ScenarioError::new(
            format!("{field}[{k}]"),
            format!("must be finite, got {}", v[k]),
        )),
        None => Ok(()),
    }
}

/// `s` below the airspeed (by more than rounding: `[0.6, 0.8]` at speed 1 is as fast).
fn below_airspeed(field: &str, s: f64, airspeed: f64) -> Result<(), ScenarioError> {
    if s < airspeed * (1.0 - 1e-12) {
        Ok(())
    } else {
        Err(ScenarioError::new(
            field,
            format!(
                "the wind speed {s} is not below the airspeed {airspeed}: the aircraft could \
                 not make way against it"
            ),
        ))
    }
}

impl WindGrid {
    /// Shape, finite values, spacing > 0, every node slower than the airspeed, start and goal
    /// inside the grid.
    fn validate(&self, airspeed: f64, ends: [&[f64]; 2]) -> Result<(), ScenarioError> {
        for (name, p) in [("origin", &self.origin), ("spacing", &self.spacing)] {
            if p.len() != 2 {
                return Err(ScenarioError::new(
                    format!("wind.grid.{name}"),
                    format!("must have 2 components, got {}", p.len()),
                ));
            }
            finite_all(&format!("wind.grid.{name}"), p)?;
        }
        for (k, &h) in self.spacing.iter().enumerate() {
            if h <= 0.0 {
                return Err(ScenarioError::new(
                    format!("wind.grid.spacing[{k}]"),
                    format!("must be > 0, got {h}"),
                ));
            }
        }
        let nx = self.check_shape()?;
        for (j, (ur, vr)) in self.u.iter().zip(&self.v).enumerate() {
            finite_all(&format!("wind.grid.u[{j}]"), ur)?;
            finite_all(&format!("wind.grid.v[{j}]"), vr)?;
            for (i, (a, b)) in ur.iter().zip(vr).enumerate() {
                below_airspeed(&format!("wind.grid.u[{j}][{i}]"), a.hypot(*b), airspeed)?;
            }
        }
        self.check_interpolant(airspeed)?;
        let ny = self.u.len();
        for (name, p) in [("start", ends[0]), ("goal", ends[1])] {
            let inside = (0..2).all(|a| {
                let top = self.origin[a] + [nx - 1, ny - 1][a] as f64 * self.spacing[a];
                (self.origin[a]..=top).contains(&p[a])
            });
            if !inside {
                return Err(ScenarioError::new(
                    "wind.grid",
                    format!("does not contain the {name} {:?}", &p[..2]),
                ));
            }
        }
        Ok(())
    }

    /// The model's grid input over the flattened components `u`, `v` (a validated shape).
    fn input<'a>(&self, u: &'a [f64], v: &'a [f64]) -> GridInput<'a> {
        GridInput {
            origin: [self.origin[0], self.origin[1]],
            spacing: [self.spacing[0], self.spacing[1]],
            nx: self.u[0].len(),
            ny: self.u.len(),
            u,
            v,
        }
    }

    /// Not only the nodes but the interpolant between them slower than the airspeed, by a
    /// proven bound per cell ([`crate::model::wind::GridField::speed_excess`]; the frame is irrelevant: the
    /// interpolant's values do not change under scaling).
    fn check_interpolant(&self, airspeed: f64) -> Result<(), ScenarioError> {
        let (u, v) = (self.u.concat(), self.v.concat());
        let unit = Frame {
            origin: [0.0; 3],
            length: 1.0,
            speed: 1.0,
            dim: 2,
        };
        let excess = match WindField::grid(&self.input(&u, &v), &unit) {
            WindField::Grid(g) => g.speed_excess(airspeed * (1.0 - 1e-12)),
            // A grid input always gives a grid.
            WindField::Uniform(_) => None,
        };
        let Some(e) = excess else {
            return Ok(());
        };
        let ([i, j], [x, y]) = (e.cell, e.position);
        let place = format!(
            "at [{x}, {y}] (scenario units; wgs84: metres east/north of the origin), in the cell \
             between nodes [{j}][{i}] and [{}][{}]",
            j + 1,
            i + 1
        );
        let what = if e.attained {
            format!("the interpolated wind reaches {} {place}", e.speed)
        } else {
            format!(
                "the interpolated wind may reach {} (a proven bound that could not be \
                 narrowed) {place}",
                e.speed
            )
        };
        Err(ScenarioError::new(
            "wind.grid",
            format!(
                "{what}, not below the airspeed {airspeed}: the nodes are slower, but the bicubic \
                 interpolant overshoots between them; smooth the field or refine the grid"
            ),
        ))
    }

    /// `u` and `v`: at least 2 rows of the same length ≥ 2, the same shape, at most
    /// [`MAX_WIND_NODES`] nodes. Returns the row length.
    fn check_shape(&self) -> Result<usize, ScenarioError> {
        let nx = self.u.first().map_or(0, Vec::len);
        for (name, rows) in [("u", &self.u), ("v", &self.v)] {
            if rows.len() < 2 {
                return Err(ScenarioError::new(
                    format!("wind.grid.{name}"),
                    format!("needs at least 2 rows, got {}", rows.len()),
                ));
            }
            for (j, r) in rows.iter().enumerate() {
                if r.len() < 2 || r.len() != nx {
                    return Err(ScenarioError::new(
                        format!("wind.grid.{name}[{j}]"),
                        format!(
                            "rows must all have the same length ≥ 2 (row 0 of u has {nx}), got {}",
                            r.len()
                        ),
                    ));
                }
            }
        }
        if self.v.len() != self.u.len() {
            return Err(ScenarioError::new(
                "wind.grid.v",
                format!(
                    "must have as many rows as u ({}), got {}",
                    self.u.len(),
                    self.v.len()
                ),
            ));
        }
        if nx * self.u.len() > MAX_WIND_NODES {
            return Err(ScenarioError::new(
                "wind.grid.u",
                format!("at most {MAX_WIND_NODES} nodes are accepted"),
            ));
        }
        Ok(nx)
    }
}
