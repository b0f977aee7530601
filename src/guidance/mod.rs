//! Path guidance (MODEL.md 10): a chain of straight legs and circular arcs with a continuous
//! tangent, the signed cross-track error to the active segment, segment switching, the two
//! heading laws (the paper's PD on the cross-track error, eq. `eyacl`, and line of sight), and
//! the standard lawn-mowing survey.
//!
//! Horizontal coordinates are NED: x north, y east (m); a course chi is measured from north
//! towards east, so the direction of course chi is (cos chi, sin chi) and the starboard normal is
//! (-sin chi, cos chi). The cross-track error is positive to starboard of the path direction.

mod validate;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::control::blocks::wrap_pi;
use crate::error::ModelError;
use crate::params::KNOT_MPS;
use crate::shared::Shared;

/// One piece of a path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Segment {
    /// Straight leg from `start` to `end` (m, NED x/y).
    Line { start: [f64; 2], end: [f64; 2] },
    /// Circular arc around `center` of `radius`, from the polar angle `start_angle` (rad, from
    /// north towards east, of the point as seen from the centre) over `sweep` rad: sweep > 0
    /// turns to starboard (clockwise seen from above), sweep < 0 to port.
    Arc {
        center: [f64; 2],
        radius: f64,
        start_angle: f64,
        sweep: f64,
    },
}

/// Where the vehicle is relative to a segment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// Distance travelled along the segment to the nearest point, m (may be < 0 or > length).
    pub along: f64,
    /// Signed cross-track error, m, positive to starboard of the path direction.
    pub cross_track: f64,
    /// Path course at the nearest point, rad.
    pub course: f64,
    /// Curvature of the segment, 1/m, positive for a starboard turn.
    pub curvature: f64,
}

fn v2(a: [f64; 2]) -> Vector2<f64> {
    Vector2::new(a[0], a[1])
}

impl Segment {
    pub fn length(&self) -> f64 {
        match *self {
            Segment::Line { start, end } => (v2(end) - v2(start)).norm(),
            Segment::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// Point at distance `s` along the segment (extrapolated beyond its ends for lines).
    pub fn point_at(&self, s: f64) -> Vector2<f64> {
        match *self {
            Segment::Line { start, end } => {
                let d = v2(end) - v2(start);
                let l = d.norm();
                v2(start) + d * (s / l)
            }
            Segment::Arc {
                center,
                radius,
                start_angle,
                sweep,
            } => {
                let a = start_angle + sweep.signum() * s / radius;
                v2(center) + Vector2::new(a.cos(), a.sin()) * radius
            }
        }
    }

    /// Course of the path at distance `s`, rad.
    pub fn course_at(&self, s: f64) -> f64 {
        match *self {
            Segment::Line { start, end } => {
                let d = v2(end) - v2(start);
                d[1].atan2(d[0])
            }
            Segment::Arc {
                radius,
                start_angle,
                sweep,
                ..
            } => {
                let a = start_angle + sweep.signum() * s / radius;
                wrap_pi(a + sweep.signum() * std::f64::consts::FRAC_PI_2)
            }
        }
    }

    pub fn start_point(&self) -> Vector2<f64> {
        self.point_at(0.0)
    }

    pub fn end_point(&self) -> Vector2<f64> {
        self.point_at(self.length())
    }

    pub fn curvature(&self) -> f64 {
        match *self {
            Segment::Line { .. } => 0.0,
            Segment::Arc { radius, sweep, .. } => sweep.signum() / radius,
        }
    }

    /// Projects the horizontal position `p` (m) onto the segment.
    pub fn project(&self, p: Vector2<f64>) -> Projection {
        match *self {
            Segment::Line { start, end } => {
                let a = v2(start);
                let d = v2(end) - a;
                let t = d / d.norm();
                let n = Vector2::new(-t[1], t[0]);
                let r = p - a;
                Projection {
                    along: r.dot(&t),
                    cross_track: r.dot(&n),
                    course: t[1].atan2(t[0]),
                    curvature: 0.0,
                }
            }
            Segment::Arc {
                center,
                radius,
                start_angle,
                sweep,
            } => {
                let r = p - v2(center);
                let dist = r.norm();
                let dir = sweep.signum();
                // Angle of the position around the centre, measured in the direction of travel
                // from the arc's middle, so that the whole arc (|sweep| < 2 pi) is unambiguous.
                let mid = start_angle + sweep / 2.0;
                let angle = if dist > 0.0 { r[1].atan2(r[0]) } else { mid };
                let progress = dir * wrap_pi(angle - mid) + sweep.abs() / 2.0;
                let polar = start_angle + dir * progress;
                Projection {
                    along: progress * radius,
                    // Starboard turn: the centre is to starboard, inside is positive.
                    cross_track: dir * (radius - dist),
                    course: wrap_pi(polar + dir * std::f64::consts::FRAC_PI_2),
                    curvature: dir / radius,
                }
            }
        }
    }
}

/// A chain of segments with a continuous tangent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Path {
    segments: Shared<Vec<Segment>>,
}

/// Largest position gap (m) and course jump (rad) accepted between consecutive segments.
pub const JOIN_TOLERANCE_M: f64 = 1e-6;
pub const JOIN_TOLERANCE_RAD: f64 = 1e-6;

impl Path {
    /// Checks that every segment has positive length and that they join with a continuous
    /// tangent.
    pub fn new(segments: Vec<Segment>) -> Result<Path, ModelError> {
        if segments.is_empty() {
            return Err(ModelError::input("path", "has no segments"));
        }
        for (i, s) in segments.iter().enumerate() {
            if !(s.length() > 0.0 && s.length().is_finite()) {
                return Err(ModelError::input(
                    "path",
                    format!("segment {i} has length {}", s.length()),
                ));
            }
            if let Segment::Arc { radius, sweep, .. } = s {
                if radius.is_nan() || *radius <= 0.0 || sweep.abs() >= std::f64::consts::TAU {
                    return Err(ModelError::input(
                        "path",
                        format!("arc {i}: radius must be > 0 and |sweep| < 2 pi"),
                    ));
                }
            }
        }
        for i in 1..segments.len() {
            let (a, b) = (&segments[i - 1], &segments[i]);
            let gap = (a.end_point() - b.start_point()).norm();
            let turn = wrap_pi(b.course_at(0.0) - a.course_at(a.length())).abs();
            if gap > JOIN_TOLERANCE_M || turn > JOIN_TOLERANCE_RAD {
                return Err(ModelError::input(
                    "path",
                    format!(
                        "segments {} and {i} do not join smoothly (gap {gap:.3e} m, course jump {turn:.3e} rad)",
                        i - 1
                    ),
                ));
            }
        }
        Ok(Path {
            segments: Shared::new(segments),
        })
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    pub fn length(&self) -> f64 {
        self.segments.iter().map(Segment::length).sum()
    }

    /// Straight legs through `waypoints` (m, NED x/y), each corner rounded by an arc of
    /// `radius` tangent to both legs (a fillet). Legs shortened to zero by two fillets are
    /// dropped, so three waypoints of a U-turn 2 R wide give a semicircle. Errors if a leg is
    /// too short for its fillets, or on a reversal (a 180 deg corner has no fillet).
    pub fn from_waypoints(waypoints: &[[f64; 2]], radius: f64) -> Result<Path, ModelError> {
        if waypoints.len() < 2 {
            return Err(ModelError::input("waypoints", "need at least two"));
        }
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(ModelError::input("radius", "must be finite and > 0"));
        }
        let w: Vec<Vector2<f64>> = waypoints.iter().map(|p| v2(*p)).collect();
        for i in 1..w.len() {
            if (w[i] - w[i - 1]).norm() <= JOIN_TOLERANCE_M {
                return Err(ModelError::input(
                    "waypoints",
                    format!("waypoints {} and {i} coincide", i - 1),
                ));
            }
        }
        // Tangent length of the fillet at each interior corner.
        let n = w.len();
        let mut cut = vec![0.0; n];
        let mut turn = vec![0.0; n];
        for i in 1..n - 1 {
            let din = w[i] - w[i - 1];
            let dout = w[i + 1] - w[i];
            let t = wrap_pi(dout[1].atan2(dout[0]) - din[1].atan2(din[0]));
            if t.abs() > std::f64::consts::PI - 1e-9 {
                return Err(ModelError::input(
                    "waypoints",
                    format!("waypoint {i} reverses the path; use two corners"),
                ));
            }
            turn[i] = t;
            cut[i] = radius * (t.abs() / 2.0).tan();
        }
        let mut segments = Vec::new();
        for i in 0..n - 1 {
            let d = w[i + 1] - w[i];
            let l = d.norm();
            let t = d / l;
            let (c0, c1) = (cut[i], cut[i + 1]);
            if c0 + c1 > l + JOIN_TOLERANCE_M {
                return Err(ModelError::input(
                    "waypoints",
                    format!(
                        "leg {i} is {l:.3} m, shorter than its fillets ({:.3} m): reduce the radius",
                        c0 + c1
                    ),
                ));
            }
            if l - c0 - c1 > JOIN_TOLERANCE_M {
                let a = w[i] + t * c0;
                let b = w[i + 1] - t * c1;
                segments.push(Segment::Line {
                    start: [a[0], a[1]],
                    end: [b[0], b[1]],
                });
            }
            if i + 1 < n - 1 && turn[i + 1] != 0.0 {
                let tv = turn[i + 1];
                let dir = tv.signum();
                let entry = w[i + 1] - t * c1;
                // The centre lies on the inside normal: starboard (-t_y, t_x) for dir > 0.
                let normal = Vector2::new(-t[1], t[0]) * dir;
                let center = entry + normal * radius;
                let r = entry - center;
                segments.push(Segment::Arc {
                    center: [center[0], center[1]],
                    radius,
                    start_angle: r[1].atan2(r[0]),
                    sweep: tv,
                });
            }
        }
        Path::new(segments)
    }
}

/// The standard survey (MODEL.md 10), all lengths in m, speed in m/s, depth in m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lawnmower {
    pub leg_length: f64,
    pub spacing: f64,
    pub legs: usize,
    pub depth: f64,
    pub speed: f64,
}

impl Default for Lawnmower {
    /// MODEL.md 10: 6 legs of 200 m north/south, 50 m apart stepping east, semicircular turns
    /// (radius = spacing / 2 = 25 m), 60 m depth, 4 kn.
    fn default() -> Self {
        Lawnmower {
            leg_length: 200.0,
            spacing: 50.0,
            legs: 6,
            depth: 60.0,
            speed: 4.0 * KNOT_MPS,
        }
    }
}

impl Lawnmower {
    /// Legs from the origin heading north, the first turn to starboard (east), joined by
    /// semicircles of radius spacing / 2.
    pub fn path(&self) -> Result<Path, ModelError> {
        if self.legs == 0
            || self.leg_length.is_nan()
            || self.leg_length <= 0.0
            || self.spacing.is_nan()
            || self.spacing <= 0.0
        {
            return Err(ModelError::input(
                "lawnmower",
                "needs >= 1 leg, leg_length > 0 and spacing > 0",
            ));
        }
        let r = self.spacing / 2.0;
        let mut segments = Vec::with_capacity(2 * self.legs - 1);
        for k in 0..self.legs {
            let y = k as f64 * self.spacing;
            let north = k % 2 == 0;
            let (x0, x1) = if north {
                (0.0, self.leg_length)
            } else {
                (self.leg_length, 0.0)
            };
            segments.push(Segment::Line {
                start: [x0, y],
                end: [x1, y],
            });
            if k + 1 < self.legs {
                // Heading north, turning east is to starboard; heading south, to port.
                let (start_angle, sweep) = if north {
                    (-std::f64::consts::FRAC_PI_2, std::f64::consts::PI)
                } else {
                    (-std::f64::consts::FRAC_PI_2, -std::f64::consts::PI)
                };
                segments.push(Segment::Arc {
                    center: [x1, y + r],
                    radius: r,
                    start_angle,
                    sweep,
                });
            }
        }
        Path::new(segments)
    }
}

/// The heading law that turns a cross-track error into a heading reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum HeadingLaw {
    /// The paper's outer PD on the cross-track error (eq. `eyacl`), gains in
    /// [`crate::control::Gains`].
    CrossTrackPd,
    /// Line of sight psi_ref = course - atan(e_ct / Delta), lookahead Delta (m).
    Los { lookahead: f64 },
}

/// Line-of-sight heading (MODEL.md 10): path course - atan(e_ct / Delta).
pub fn los_heading(course: f64, cross_track: f64, lookahead: f64) -> f64 {
    wrap_pi(course - (cross_track / lookahead).atan())
}

/// What guidance hands the heading autopilot at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackReference {
    /// Signed cross-track error, m (positive: vehicle to starboard of the path).
    pub cross_track: f64,
    /// Its rate from the measured ground velocity (its component along the starboard normal),
    /// m/s, without differencing (a diagnostic: the present laws damp the track with the sway
    /// v_r instead, which a current does not bias).
    #[serde(default)]
    pub cross_track_rate: f64,
    /// Path course at the nearest point, rad.
    pub course: f64,
    /// Rate of the path course as the vehicle moves, rad/s (the arc's feed-forward).
    pub course_rate: f64,
}

/// Time over which the course rate blends from one segment's to the next's, s (centred on the
/// join); MODEL.md 10 feeds the arc's course rate forward, which near a join is this blend of
/// the two segments' rates. Where a leg meets an arc the curvature steps from 0 to 1 / R, and so did the course
/// rate the yaw loop follows: the vehicle cannot step its yaw rate, and the loop's rate term
/// K_dpsi (r - r_ref) with the side-slip feed-forward turned the step into a one-sample rudder
/// kick of 1.8 rad per rad/s of the step (0.15 rad at 4 kn on a 25 m turn, six times the turn's
/// whole feed-forward K_rff V / R, docs/autopilot-design.md 4), followed by an alternation. The
/// course rate is the path's curvature averaged over the stretch the vehicle covers in this
/// time around its nearest point (a linear ramp through a join, as a clothoid transition
/// would give): per sample it changes by (h / T) V / R, so the kick is below K_rff V / R for
/// T >= 1.8 h / K_rff = 0.3 s at h = 0.05 s; 1 s keeps a factor three. The ramp is centred,
/// so it adds no lag; flying it rather than the corner moves the track by about
/// (V T)^2 / (24 R), 7 mm at 4 kn on the 25 m turns.
pub const COURSE_RATE_BLEND_S: f64 = 1.0;

/// Mean curvature (1/m) of `segs` over the stretch of `length` m centred `along` m into segment
/// `active`; before the first segment and after the last their own curvature continues.
fn mean_curvature(segs: &[Segment], active: usize, along: f64, length: f64) -> f64 {
    let (lo, hi) = (along - length / 2.0, along + length / 2.0);
    let seg = &segs[active];
    let mut integral = seg.curvature() * (hi.min(seg.length()) - lo.max(0.0)).max(0.0);
    // Before the active segment, walking back.
    let mut rest = (-lo).min(length);
    let mut k = active;
    while rest > 0.0 {
        let (curvature, len) = match k.checked_sub(1) {
            Some(prev) => (segs[prev].curvature(), segs[prev].length()),
            None => (segs[0].curvature(), f64::INFINITY),
        };
        integral += curvature * rest.min(len);
        rest -= len;
        k = k.saturating_sub(1);
    }
    // After it, walking on.
    let mut rest = (hi - seg.length()).min(length);
    let mut k = active;
    while rest > 0.0 {
        let (curvature, len) = match segs.get(k + 1) {
            Some(next) => (next.curvature(), next.length()),
            None => (segs[segs.len() - 1].curvature(), f64::INFINITY),
        };
        integral += curvature * rest.min(len);
        rest -= len;
        k += 1;
    }
    integral / length
}

/// Follows a path: keeps the active segment and projects the vehicle onto it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathFollower {
    path: Path,
    active: usize,
    complete: bool,
    last: Projection,
    /// The frame of the straight leg last projected onto, worked out once per leg.
    #[serde(skip)]
    leg: LegMemo,
}

/// A straight leg's fixed terms, computed as [`Segment::project`] and
/// [`PathFollower::update`] compute them: a control step then costs two dot products per
/// projection instead of a norm, an atan2 and a sin-cos (~250 instructions).
#[derive(Debug, Clone, Copy)]
struct LegFrame {
    /// Index of the leg in the path.
    index: usize,
    start: Vector2<f64>,
    /// Unit direction and starboard normal.
    tangent: Vector2<f64>,
    normal: Vector2<f64>,
    /// m
    length: f64,
    /// rad, and the unit vector (cos, sin) of it (not `tangent` to the last bit).
    course: f64,
    course_direction: Vector2<f64>,
}

impl LegFrame {
    fn of(index: usize, start: [f64; 2], end: [f64; 2]) -> LegFrame {
        let a = v2(start);
        let d = v2(end) - a;
        let t = d / d.norm();
        let course = t[1].atan2(t[0]);
        LegFrame {
            index,
            start: a,
            tangent: t,
            normal: Vector2::new(-t[1], t[0]),
            length: d.norm(),
            course,
            course_direction: Vector2::new(course.cos(), course.sin()),
        }
    }

    /// [`Segment::project`] of the leg.
    fn project(&self, p: Vector2<f64>) -> Projection {
        let r = p - self.start;
        Projection {
            along: r.dot(&self.tangent),
            cross_track: r.dot(&self.normal),
            course: self.course,
            curvature: 0.0,
        }
    }
}

/// A cache, not part of the follower's value: followers compare and serialise the same
/// whether or not one of them has met its leg yet.
#[derive(Debug, Clone, Copy, Default)]
struct LegMemo(Option<LegFrame>);

impl PartialEq for LegMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A segment's projection, length and course direction (cos, sin) as the follower uses them.
struct Seen {
    proj: Projection,
    length: f64,
    course_direction: Vector2<f64>,
}

impl PathFollower {
    pub fn new(path: Path) -> Self {
        PathFollower {
            path,
            active: 0,
            complete: false,
            last: Projection {
                along: 0.0,
                cross_track: 0.0,
                course: 0.0,
                curvature: 0.0,
            },
            leg: LegMemo::default(),
        }
    }

    /// Projects `position` onto segment `k`: a straight leg through its memo.
    fn see(&mut self, k: usize, position: Vector2<f64>) -> Seen {
        match self.path.segments[k] {
            Segment::Line { start, end } => {
                let frame = match self.leg.0 {
                    Some(f) if f.index == k => f,
                    _ => *self.leg.0.insert(LegFrame::of(k, start, end)),
                };
                Seen {
                    proj: frame.project(position),
                    length: frame.length,
                    course_direction: frame.course_direction,
                }
            }
            ref arc => {
                let proj = arc.project(position);
                Seen {
                    proj,
                    length: arc.length(),
                    course_direction: Vector2::new(proj.course.cos(), proj.course.sin()),
                }
            }
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn active_segment(&self) -> usize {
        self.active
    }

    /// True once the along-path position passed the end of the last segment.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    pub fn last_projection(&self) -> &Projection {
        &self.last
    }

    /// Updates with the horizontal position (m) and ground velocity (NED, m/s); advances the
    /// active segment while the along-path position is past its end.
    pub fn update(&mut self, position: Vector2<f64>, velocity: Vector2<f64>) -> TrackReference {
        let mut seen = self.see(self.active, position);
        while seen.proj.along >= seen.length {
            if self.active + 1 < self.path.segments.len() {
                self.active += 1;
                seen = self.see(self.active, position);
            } else {
                self.complete = true;
                break;
            }
        }
        let Seen {
            proj,
            length,
            course_direction: t,
        } = seen;
        self.last = proj;
        let segs = self.path.segments();
        // Course rate: curvature times the speed of the nearest point, which for an arc is the
        // tangential ground speed scaled by R / distance.
        let along_speed = velocity.dot(&t);
        let scale = if proj.curvature != 0.0 {
            let r = 1.0 / proj.curvature.abs();
            let dist = (r - proj.cross_track * proj.curvature.signum()).max(0.1 * r);
            r / dist
        } else {
            1.0
        };
        let normal = Vector2::new(-t[1], t[0]);
        // The course rate through a join is blended (COURSE_RATE_BLEND_S); away from the joins
        // the mean is the segment's own curvature.
        let blend = along_speed.abs() * COURSE_RATE_BLEND_S;
        let curvature =
            if blend > 0.0 && (proj.along < blend / 2.0 || proj.along > length - blend / 2.0) {
                mean_curvature(segs, self.active, proj.along, blend)
            } else {
                proj.curvature
            };
        TrackReference {
            cross_track: proj.cross_track,
            cross_track_rate: velocity.dot(&normal),
            course: proj.course,
            course_rate: curvature * along_speed * scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn lawnmower_geometry() {
        let lm = Lawnmower::default();
        let path = lm.path().unwrap();
        assert_eq!(path.segments().len(), 11);
        let expected = 6.0 * 200.0 + 5.0 * PI * 25.0;
        assert!(close(path.length(), expected, 1e-9));
        let end = path.segments().last().unwrap().end_point();
        assert!(close(end[0], 0.0, 1e-9) && close(end[1], 250.0, 1e-9));
    }

    #[test]
    fn tangent_is_continuous() {
        let path = Lawnmower::default().path().unwrap();
        for w in path.segments().windows(2) {
            let gap = (w[0].end_point() - w[1].start_point()).norm();
            let jump = wrap_pi(w[1].course_at(0.0) - w[0].course_at(w[0].length()));
            assert!(gap < 1e-9 && jump.abs() < 1e-9, "{gap} {jump}");
        }
        // A path with a kink is refused.
        let kink = vec![
            Segment::Line {
                start: [0.0, 0.0],
                end: [10.0, 0.0],
            },
            Segment::Line {
                start: [10.0, 0.0],
                end: [10.0, 10.0],
            },
        ];
        assert!(Path::new(kink).is_err());
    }

    #[test]
    fn cross_track_on_legs() {
        let path = Lawnmower::default().path().unwrap();
        let north = path.segments()[0];
        // Heading north, east (y > 0) is starboard.
        let p = north.project(Vector2::new(50.0, 3.0));
        assert!(close(p.cross_track, 3.0, 1e-12) && close(p.along, 50.0, 1e-12));
        assert!(close(p.course, 0.0, 1e-12));
        let p = north.project(Vector2::new(50.0, -2.0));
        assert!(close(p.cross_track, -2.0, 1e-12));
        let south = path.segments()[2];
        // Heading south along y = 50, starboard is west (y < 50).
        let p = south.project(Vector2::new(120.0, 47.0));
        assert!(close(p.cross_track, 3.0, 1e-12) && close(p.along, 80.0, 1e-12));
        assert!(close(p.course.abs(), PI, 1e-12));
    }

    #[test]
    fn cross_track_on_arcs() {
        let path = Lawnmower::default().path().unwrap();
        // First turn: starboard, centre (200, 25), radius 25.
        let arc = path.segments()[1];
        assert!(close(arc.curvature(), 1.0 / 25.0, 1e-15));
        // Apex (225, 25): course east, inside (x = 220) is starboard.
        let p = arc.project(Vector2::new(220.0, 25.0));
        assert!(close(p.cross_track, 5.0, 1e-12), "{p:?}");
        assert!(close(p.course, FRAC_PI_2, 1e-12));
        assert!(close(p.along, 25.0 * FRAC_PI_2, 1e-12));
        let p = arc.project(Vector2::new(228.0, 25.0));
        assert!(close(p.cross_track, -3.0, 1e-12));
        // Second turn: port, centre (0, 75); at the apex (-25, 75) the course is east and the
        // outside (x = -27) is to starboard.
        let arc = path.segments()[3];
        let p = arc.project(Vector2::new(-27.0, 75.0));
        assert!(close(p.cross_track, 2.0, 1e-12), "{p:?}");
        assert!(close(p.course, FRAC_PI_2, 1e-12));
        // A point 45 deg into the arc.
        let a = -FRAC_PI_2 - PI / 4.0;
        let q = Vector2::new(25.0 * a.cos(), 75.0 + 25.0 * a.sin());
        let p = arc.project(q);
        assert!(close(p.along, 25.0 * PI / 4.0, 1e-9) && close(p.cross_track, 0.0, 1e-9));
    }

    #[test]
    fn segment_advances_past_the_end() {
        let path = Lawnmower::default().path().unwrap();
        let mut f = PathFollower::new(path);
        let v = Vector2::new(2.0, 0.0);
        f.update(Vector2::new(199.0, 0.5), v);
        assert_eq!(f.active_segment(), 0);
        let r = f.update(Vector2::new(200.5, 0.5), v);
        assert_eq!(f.active_segment(), 1);
        // On the arc: the course rate is the curvature times the speed (scaled for the offset).
        assert!(r.course_rate > 0.0);
        assert!(close(
            r.cross_track,
            25.0 - (0.5f64.powi(2) + 24.5f64.powi(2)).sqrt(),
            1e-12
        ));
    }

    #[test]
    fn completes_at_the_end_of_the_last_leg() {
        let path = Lawnmower {
            legs: 1,
            ..Default::default()
        }
        .path()
        .unwrap();
        let mut f = PathFollower::new(path);
        f.update(Vector2::new(199.9, 0.0), Vector2::new(2.0, 0.0));
        assert!(!f.is_complete());
        f.update(Vector2::new(200.0, 0.0), Vector2::new(2.0, 0.0));
        assert!(f.is_complete());
    }

    #[test]
    fn waypoints_reproduce_the_lawnmower() {
        let lm = Lawnmower {
            legs: 3,
            ..Default::default()
        };
        let wps = [
            [0.0, 0.0],
            [225.0, 0.0],
            [225.0, 50.0],
            [-25.0, 50.0],
            [-25.0, 100.0],
            [200.0, 100.0],
        ];
        let a = Path::from_waypoints(&wps, 25.0).unwrap();
        let b = lm.path().unwrap();
        assert!(close(a.length(), b.length(), 1e-9));
        for s in [0.0, 100.0, 250.0, 300.0, 500.0, 700.0, 800.0] {
            let pa = point_along(&a, s);
            let pb = point_along(&b, s);
            assert!((pa - pb).norm() < 1e-9, "s = {s}: {pa:?} vs {pb:?}");
        }
    }

    #[test]
    fn waypoint_fillets_are_tangent_and_checked() {
        let p = Path::from_waypoints(
            &[[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 150.0]],
            20.0,
        )
        .unwrap();
        assert_eq!(p.segments().len(), 5);
        assert!(Path::from_waypoints(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], 20.0).is_err());
        assert!(Path::from_waypoints(&[[0.0, 0.0], [10.0, 0.0], [0.0, 0.0]], 1.0).is_err());
    }

    #[test]
    fn los_points_back_to_the_path() {
        // To starboard of a north leg, steer to port (negative heading).
        assert!(los_heading(0.0, 5.0, 10.0) < 0.0);
        assert!(close(los_heading(0.0, 10.0, 10.0), -PI / 4.0, 1e-12));
        assert!(close(los_heading(0.0, 0.0, 10.0), 0.0, 0.0));
    }

    /// The frame a follower keeps per straight leg changes nothing: along a pass over the
    /// lawnmower (off the path, across every join and past the end) it gives, bit for bit,
    /// the projection of `Segment::project` and what a follower rebuilt from its serialised
    /// state (no frame kept) gives.
    #[test]
    fn a_kept_leg_frame_is_the_segments_projection() {
        let path = Lawnmower::default().path().unwrap();
        let mut kept = PathFollower::new(path.clone());
        let v = Vector2::new(1.5, -0.7);
        let mut k = 0;
        let mut s = 0.0;
        while s < path.length() + 30.0 {
            let offset = Vector2::new(0.3 * (0.01 * s).sin(), -0.8 * (0.013 * s).cos());
            let p = point_along(&path, s) + offset;
            let json = serde_json::to_string(&kept).unwrap();
            let mut rebuilt: PathFollower = serde_json::from_str(&json).unwrap();
            let a = kept.update(p, v);
            assert_eq!(a, rebuilt.update(p, v), "at s = {s} m");
            let active = &path.segments()[kept.active_segment()];
            assert_eq!(*kept.last_projection(), active.project(p), "at s = {s} m");
            k += 1;
            s = 0.37 * f64::from(k);
        }
        assert!(kept.is_complete());
    }

    fn point_along(path: &Path, mut s: f64) -> Vector2<f64> {
        for seg in path.segments() {
            if s <= seg.length() {
                return seg.point_at(s);
            }
            s -= seg.length();
        }
        path.segments().last().unwrap().end_point()
    }
}
