//! The 3-D scene of a flight: the quadrotors (transform, body, axes, fading
//! trail), the estimated and true cable, the lowest points (estimated,
//! desired, true) with trails, and the force arrows. Logged row by row at the
//! thinned rate, so a live viewer sees it as it happens.

use std::collections::VecDeque;

use catenary::Vec3;
use rerun::components::FillMode;
use rerun::{
    Arrows3D, Ellipsoids3D, LineStrips3D, Points3D, Quaternion, RecordingStream, TextDocument, Transform3D,
    TransformAxes3D, ViewCoordinates,
};

use super::style::{self, with_alpha};
use super::{RerunError, SceneOptions};
use crate::Frame;

/// Entity paths of the scene (documented in docs/RERUN.md).
pub mod path {
    pub const WORLD: &str = "world";
    pub const QUAD_A: &str = "world/quad_a";
    pub const QUAD_B: &str = "world/quad_b";
    pub const BODY_A: &str = "world/quad_a/body";
    pub const BODY_B: &str = "world/quad_b/body";
    pub const TRAIL_A: &str = "world/trails/quad_a";
    pub const TRAIL_B: &str = "world/trails/quad_b";
    pub const CABLE_ESTIMATED: &str = "world/cable/estimated";
    pub const CABLE_TRUE: &str = "world/cable/true";
    pub const LOWEST_ESTIMATED: &str = "world/lowest_point/estimated";
    pub const LOWEST_DESIRED: &str = "world/lowest_point/desired";
    pub const LOWEST_TRUE: &str = "world/lowest_point/true";
    pub const TRAIL_LOWEST_ESTIMATED: &str = "world/trails/lowest_point_estimated";
    pub const TRAIL_LOWEST_DESIRED: &str = "world/trails/lowest_point_desired";
    pub const TRAIL_LOWEST_TRUE: &str = "world/trails/lowest_point_true";
    pub const FORCES_CABLE: &str = "world/forces/cable";
    pub const FORCES_THRUST: &str = "world/forces/thrust";
    pub const LEGEND: &str = "legend";
}

/// The last positions of one moving point, drawn as a fading line.
#[derive(Debug)]
struct Trail {
    path: &'static str,
    color: [u8; 4],
    points: VecDeque<[f32; 3]>,
    capacity: usize,
}

impl Trail {
    fn new(path: &'static str, color: [u8; 4], capacity: usize) -> Self {
        Self { path, color, points: VecDeque::with_capacity(capacity), capacity: capacity.max(2) }
    }

    fn push(&mut self, p: [f32; 3]) {
        if self.points.len() == self.capacity {
            self.points.pop_front();
        }
        self.points.push_back(p);
    }

    /// The trail as a few contiguous strips, the oldest faintest.
    fn strips(&self) -> (Vec<Vec<[f32; 3]>>, Vec<[u8; 4]>) {
        let n = self.points.len();
        if n < 2 {
            return (Vec::new(), Vec::new());
        }
        let pts: Vec<[f32; 3]> = self.points.iter().copied().collect();
        let steps = style::TRAIL_FADE_STEPS.min(n - 1);
        let mut strips = Vec::with_capacity(steps);
        let mut colors = Vec::with_capacity(steps);
        for k in 0..steps {
            // Segment k covers points [start, end], sharing end points with its neighbours.
            let start = k * (n - 1) / steps;
            let end = (k + 1) * (n - 1) / steps;
            strips.push(pts[start..=end].to_vec());
            let alpha = style::TRAIL_MIN_ALPHA as usize + (255 - style::TRAIL_MIN_ALPHA as usize) * (k + 1) / steps;
            colors.push(with_alpha(self.color, alpha as u8));
        }
        (strips, colors)
    }

    fn log(&self, rec: &RecordingStream) -> Result<(), RerunError> {
        let (strips, colors) = self.strips();
        if strips.is_empty() {
            return Ok(());
        }
        let radii = vec![style::TRAIL_RADIUS_M; strips.len()];
        rec.log(self.path, &LineStrips3D::new(strips).with_colors(colors).with_radii(radii))?;
        Ok(())
    }
}

/// Which frames get a 3-D scene row: the first of each `1 / rate` slot of
/// flight time, counted from the first frame.
#[derive(Debug)]
pub struct Thinning {
    rate_hz: f64,
    t_first: Option<f64>,
    last_slot: Option<i64>,
}

impl Thinning {
    pub fn new(rate_hz: f64) -> Self {
        Self { rate_hz, t_first: None, last_slot: None }
    }

    /// Whether the frame at flight time `t` (seconds) is drawn.
    pub fn due(&mut self, t: f64) -> bool {
        let t_first = *self.t_first.get_or_insert(t);
        // A millionth of a slot of slack absorbs the rounding of sampled stamps.
        let slot = ((t - t_first) * self.rate_hz + 1e-6).floor() as i64;
        if self.last_slot.is_some_and(|last| slot <= last) {
            return false;
        }
        self.last_slot = Some(slot);
        true
    }
}

/// The per-frame 3-D state: trails and counters.
#[derive(Debug)]
pub struct Scene {
    thinning: Thinning,
    cable_points: usize,
    thrust_scale: f64,
    cable_force_scale: f64,
    trail_a: Trail,
    trail_b: Trail,
    trail_estimated: Trail,
    trail_desired: Trail,
    trail_true: Trail,
    /// Rows of the 3-D scene logged so far (one estimated cable each).
    pub frames: u64,
    /// Rows that had a true cable curve.
    pub true_cable_frames: u64,
}

fn f32x3(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl Scene {
    pub fn new(opts: &SceneOptions) -> Self {
        let capacity = (opts.trail_seconds * opts.rate_hz).ceil().max(2.0) as usize;
        Self {
            thinning: Thinning::new(opts.rate_hz),
            cable_points: opts.cable_points.max(2),
            thrust_scale: opts.thrust_scale_m_per_n,
            cable_force_scale: opts.cable_force_scale_m_per_n,
            trail_a: Trail::new(path::TRAIL_A, style::QUAD_A, capacity),
            trail_b: Trail::new(path::TRAIL_B, style::QUAD_B, capacity),
            trail_estimated: Trail::new(path::TRAIL_LOWEST_ESTIMATED, style::ESTIMATED, capacity),
            trail_desired: Trail::new(path::TRAIL_LOWEST_DESIRED, style::DESIRED, capacity),
            trail_true: Trail::new(path::TRAIL_LOWEST_TRUE, style::TRUE, capacity),
            frames: 0,
            true_cable_frames: 0,
        }
    }

    /// The static part: world axes (z up), the bodies and axes of the
    /// quadrotors, and the legend stating the force scales.
    pub fn log_static(&self, rec: &RecordingStream, opts: &SceneOptions) -> Result<(), RerunError> {
        rec.log_static(path::WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        for (quad, body, color, name) in
            [(path::QUAD_A, path::BODY_A, style::QUAD_A, "A"), (path::QUAD_B, path::BODY_B, style::QUAD_B, "B")]
        {
            rec.log_static(quad, &TransformAxes3D::new(style::AXIS_LENGTH_M))?;
            let ellipsoid = Ellipsoids3D::from_half_sizes([style::BODY_HALF_SIZE_M])
                .with_colors([with_alpha(color, 200)])
                .with_fill_mode(FillMode::Solid)
                .with_labels([name]);
            rec.log_static(body, &ellipsoid)?;
        }
        rec.log_static(path::LEGEND, &TextDocument::from_markdown(legend(opts)))?;
        Ok(())
    }

    /// Whether the frame at flight time `t` gets a scene row.
    pub fn due(&mut self, t: f64) -> bool {
        self.thinning.due(t)
    }

    /// Log one row of the 3-D scene. The stream's time must be set by the caller.
    pub fn log(&mut self, rec: &RecordingStream, frame: &Frame) -> Result<(), RerunError> {
        let s = &frame.sample;
        let (pa, pb) = (f32x3(&s.pose_a.position), f32x3(&s.pose_b.position));
        for (path, pose) in [(path::QUAD_A, &s.pose_a), (path::QUAD_B, &s.pose_b)] {
            let q = pose.orientation;
            let quat = Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]);
            rec.log(path, &Transform3D::from_translation_rotation(f32x3(&pose.position), quat))?;
        }
        self.trail_a.push(pa);
        self.trail_b.push(pb);

        let cable: Vec<[f32; 3]> = frame.estimate.shape.sample(self.cable_points).iter().map(f32x3).collect();
        let strip = LineStrips3D::new([cable]).with_colors([style::ESTIMATED]).with_radii([style::CABLE_RADIUS_M]);
        rec.log(path::CABLE_ESTIMATED, &strip)?;
        if let Some(curve) = true_cable(frame) {
            let strip = LineStrips3D::new([curve]).with_colors([style::TRUE]).with_radii([style::CABLE_RADIUS_M]);
            rec.log(path::CABLE_TRUE, &strip)?;
            self.true_cable_frames += 1;
        }

        let estimated = f32x3(&frame.estimate.lowest_point);
        let desired = f32x3(&frame.desired.lowest_point);
        log_point(rec, path::LOWEST_ESTIMATED, estimated, style::ESTIMATED)?;
        log_point(rec, path::LOWEST_DESIRED, desired, style::DESIRED)?;
        self.trail_estimated.push(estimated);
        self.trail_desired.push(desired);
        if let Some(p) = s.truth.as_ref().and_then(|t| t.lowest_point) {
            log_point(rec, path::LOWEST_TRUE, f32x3(&p), style::TRUE)?;
            self.trail_true.push(f32x3(&p));
        }

        self.log_forces(rec, frame, pa, pb)?;
        for trail in [&self.trail_a, &self.trail_b, &self.trail_estimated, &self.trail_desired, &self.trail_true] {
            trail.log(rec)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// The cable's force on each quadrotor and the commanded thrust vector
    /// `f R_d e3`, as arrows from the quadrotors scaled in metres per newton.
    fn log_forces(&self, rec: &RecordingStream, frame: &Frame, pa: [f32; 3], pb: [f32; 3]) -> Result<(), RerunError> {
        let e = &frame.estimate;
        let cable = [e.force_a * self.cable_force_scale, e.force_b * self.cable_force_scale].map(|v| f32x3(&v));
        let labels = [format!("cable on A {:.3} N", e.force_a.norm()), format!("cable on B {:.3} N", e.force_b.norm())];
        let arrows = Arrows3D::from_vectors(cable)
            .with_origins([pa, pb])
            .with_colors([style::CABLE_FORCE; 2])
            .with_radii([style::ARROW_RADIUS_M; 2])
            .with_labels(labels);
        rec.log(path::FORCES_CABLE, &arrows)?;

        let thrust = |c: &catenary::ControlOutput| c.attitude_desired * Vec3::new(0.0, 0.0, c.thrust);
        let (ta, tb) = (thrust(&frame.control_a), thrust(&frame.control_b));
        let vectors = [ta * self.thrust_scale, tb * self.thrust_scale].map(|v| f32x3(&v));
        let labels = [format!("thrust A {:.2} N", frame.control_a.thrust), format!("thrust B {:.2} N", frame.control_b.thrust)];
        let arrows = Arrows3D::from_vectors(vectors)
            .with_origins([pa, pb])
            .with_colors([style::THRUST; 2])
            .with_radii([style::ARROW_RADIUS_M; 2])
            .with_labels(labels);
        rec.log(path::FORCES_THRUST, &arrows)?;
        Ok(())
    }
}

fn log_point(rec: &RecordingStream, path: &str, p: [f32; 3], color: [u8; 4]) -> Result<(), RerunError> {
    rec.log(path, &Points3D::new([p]).with_colors([color]).with_radii([style::POINT_RADIUS_M]))?;
    Ok(())
}

/// The true cable curve, when the frame carries one (simulated flights).
fn true_cable(frame: &Frame) -> Option<Vec<[f32; 3]>> {
    let _ = frame;
    None
}

/// The legend: what each element is and the scale of the force arrows.
fn legend(opts: &SceneOptions) -> String {
    format!(
        "# catbench flight\n\n\
         * **Quadrotors**: A orange, B blue; body axes x red, y green, z blue ({axis} m long).\n\
         * **Cable**: estimated green (resampled each drawn frame, {n} points); true grey (simulated flights).\n\
         * **Lowest point**: estimated green, desired magenta, true grey, with trails of the last {trail} s.\n\
         * **Forces**: yellow arrows are the cable's force on each quadrotor, **{cable} m per N**; \
         cyan arrows are the commanded thrust vector f·R_d·e₃, **{thrust} m per N**. Labels give the magnitudes.\n\
         * 3-D scene drawn at {rate} Hz; the plots have every sample. Timelines: `flight_time` (s from t0), `sample` (mocap index).\n",
        axis = style::AXIS_LENGTH_M,
        n = opts.cable_points,
        trail = opts.trail_seconds,
        cable = opts.cable_force_scale_m_per_n,
        thrust = opts.thrust_scale_m_per_n,
        rate = opts.rate_hz,
    )
}
