//! Reference trajectories: waypoints joined by straight lines at constant speed (the
//! paper's sec. 4.1), with optional holds, or a constant point.

use airship_control::ReferenceSample;
use airship_math::Vec3;
use serde::{Deserialize, Serialize};

/// One waypoint of a path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position in G, m.
    pub position_m: [f64; 3],
    /// Time to hold at this waypoint after reaching it, s (default 0).
    #[serde(default)]
    pub hold_s: f64,
}

#[derive(Clone, Debug, PartialEq)]
struct Segment {
    t0: f64,
    t1: f64,
    p0: Vec3,
    p1: Vec3,
}

/// Straight segments between waypoints flown at `speed_m_s`; after the last
/// waypoint the reference holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointPath {
    segments: Vec<Segment>,
    end: Vec3,
    heading_rad: f64,
}

impl WaypointPath {
    /// Builds the path from `start_g` (m, G) through `waypoints` at `speed_m_s`, heading
    /// `heading_rad`; refuses a speed that is not a finite number > 0, a non-finite start,
    /// waypoint or heading, and a hold that is not a finite number >= 0 (naming the field).
    pub fn try_new(start_g: Vec3, waypoints: &[Waypoint], speed_m_s: f64, heading_rad: f64) -> Result<Self, crate::SimError> {
        let err = |field, value, allowed: &'static str| Err(crate::SimError::OutOfRange { field, value, allowed: allowed.into() });
        if !(speed_m_s.is_finite() && speed_m_s > 0.0) {
            return err("speed_m_s", speed_m_s, "a finite number > 0");
        }
        if let Some(x) = start_g.iter().find(|x| !x.is_finite()) {
            return err("start_m", *x, "finite numbers");
        }
        if !heading_rad.is_finite() {
            return err("heading_rad", heading_rad, "a finite number");
        }
        for w in waypoints {
            if let Some(x) = w.position_m.iter().find(|x| !x.is_finite()) {
                return err("waypoints[].position_m", *x, "finite numbers");
            }
            if !(w.hold_s.is_finite() && w.hold_s >= 0.0) {
                return err("waypoints[].hold_s", w.hold_s, "a finite number >= 0");
            }
        }
        Ok(Self::checked(start_g, waypoints, speed_m_s, heading_rad))
    }

    fn checked(start_g: Vec3, waypoints: &[Waypoint], speed_m_s: f64, heading_rad: f64) -> Self {
        let mut segments = Vec::with_capacity(waypoints.len());
        let (mut t, mut p) = (0.0, start_g);
        for w in waypoints {
            let q = Vec3::from(w.position_m);
            let dur = (q - p).norm() / speed_m_s;
            if dur > 0.0 {
                segments.push(Segment { t0: t, t1: t + dur, p0: p, p1: q });
            }
            t += dur + w.hold_s;
            p = q;
        }
        WaypointPath { segments, end: p, heading_rad }
    }

    /// The moving segments as `(t_start_s, t_end_s, from_g, to_g)`.
    pub fn ramps(&self) -> impl Iterator<Item = (f64, f64, Vec3, Vec3)> + '_ {
        self.segments.iter().map(|s| (s.t0, s.t1, s.p0, s.p1))
    }

    fn sample(&self, t: f64) -> (Vec3, Vec3) {
        for s in &self.segments {
            if t < s.t0 {
                return (s.p0, Vec3::zeros());
            }
            if t < s.t1 {
                let v = (s.p1 - s.p0) / (s.t1 - s.t0);
                return (s.p0 + v * (t - s.t0), v);
            }
        }
        (self.end, Vec3::zeros())
    }
}

/// A reference trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// Hold a constant point with a constant heading.
    Point {
        /// Position in G, m.
        position_g: Vec3,
        /// Heading, rad.
        heading_rad: f64,
    },
    /// Waypoints joined by straight lines.
    Waypoints(WaypointPath),
    /// A constant velocity from a start point: `r(t) = start + v t` (the objective of Hua et
    /// al.'s velocity laws, Props. 2-3, which track `v` and leave the position free).
    Velocity {
        /// Position at t = 0 in G, m.
        start_g: Vec3,
        /// Velocity in G, m/s.
        velocity_g: Vec3,
        /// Heading, rad.
        heading_rad: f64,
    },
}

impl Reference {
    /// The reference at time `t_s`. The acceleration is zero (piecewise-linear path;
    /// the corner impulses are not represented, as the paper's law does not use them).
    #[inline]
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        let (p, v, h) = match self {
            Reference::Point { position_g, heading_rad } => (*position_g, Vec3::zeros(), *heading_rad),
            Reference::Waypoints(w) => {
                let (p, v) = w.sample(t_s);
                (p, v, w.heading_rad)
            }
            Reference::Velocity { start_g, velocity_g, heading_rad } => (start_g + velocity_g * t_s, *velocity_g, *heading_rad),
        };
        ReferenceSample { position_g: p, velocity_g: v, acceleration_g: Vec3::zeros(), jerk_g: Vec3::zeros(), heading_rad: h }
    }

    /// The moving segments (none for a point or a constant velocity).
    pub fn ramps(&self) -> Vec<(f64, f64, Vec3, Vec3)> {
        match self {
            Reference::Point { .. } | Reference::Velocity { .. } => Vec::new(),
            Reference::Waypoints(w) => w.ramps().collect(),
        }
    }
}

#[cfg(test)]
mod tests {

    /// What would make the path NaN is refused, with the field named.
    #[test]
    fn a_path_that_cannot_be_flown_is_refused() {
        let wp = |p: [f64; 3], hold_s: f64| Waypoint { position_m: p, hold_s };
        let ok = [wp([0.0, 0.0, 5.0], 1.0)];
        let field = |r: Result<WaypointPath, crate::SimError>| match r {
            Err(crate::SimError::OutOfRange { field, .. }) => field,
            Ok(_) => "accepted",
        };
        assert_eq!(field(WaypointPath::try_new(Vec3::zeros(), &ok, 0.0, 0.0)), "speed_m_s");
        assert_eq!(field(WaypointPath::try_new(Vec3::zeros(), &ok, f64::NAN, 0.0)), "speed_m_s");
        assert_eq!(field(WaypointPath::try_new(Vec3::new(f64::INFINITY, 0.0, 0.0), &ok, 0.5, 0.0)), "start_m");
        assert_eq!(field(WaypointPath::try_new(Vec3::zeros(), &ok, 0.5, f64::NAN)), "heading_rad");
        assert_eq!(field(WaypointPath::try_new(Vec3::zeros(), &[wp([0.0, f64::NAN, 1.0], 0.0)], 0.5, 0.0)), "waypoints[].position_m");
        assert_eq!(field(WaypointPath::try_new(Vec3::zeros(), &[wp([0.0, 0.0, 1.0], -1.0)], 0.5, 0.0)), "waypoints[].hold_s");
        assert_eq!(field(WaypointPath::try_new(Vec3::zeros(), &ok, 0.5, 0.0)), "accepted");
    }
    use super::*;

    #[test]
    fn paper_path_timing() {
        let wps: Vec<Waypoint> =
            [[0.0, 0.0, 5.0], [5.0, 0.0, 5.0], [5.0, 5.0, 5.0]].iter().map(|p| Waypoint { position_m: *p, hold_s: 0.0 }).collect();
        let r = Reference::Waypoints(WaypointPath::try_new(Vec3::zeros(), &wps, 0.5, 0.0).unwrap());
        assert_eq!(r.sample(0.0).position_g, Vec3::zeros());
        assert!((r.sample(5.0).position_g - Vec3::new(0.0, 0.0, 2.5)).norm() < 1e-12);
        assert!((r.sample(15.0).position_g - Vec3::new(2.5, 0.0, 5.0)).norm() < 1e-12);
        assert!((r.sample(25.0).velocity_g - Vec3::new(0.0, 0.5, 0.0)).norm() < 1e-12);
        assert_eq!(r.sample(45.0).position_g, Vec3::new(5.0, 5.0, 5.0));
        assert_eq!(r.ramps().len(), 3);
    }
}
