//! The 3-D scene of a flight: the quadrotors (transform, body, axes, fading
//! trail), the estimated and true cable (loaded when a load hangs), the
//! lowest points (estimated, desired, true) with trails, the estimate's
//! covariance as an ellipsoid, the load as a box hanging at the hook, and
//! the force arrows, at the thinned rate.
//! Rows are buffered per entity and sent with `send_columns` every
//! `scene_batch_rows` rows (1 for a live viewer, so it sees each frame at once).

use std::collections::VecDeque;

use catenary::Vec3;
use rerun::components::FillMode;
use rerun::{Arrows3D, Ellipsoids3D, LineStrips3D, Points3D, Quaternion, RecordingStream, TextDocument, TransformAxes3D, ViewCoordinates};

use super::columns::EntityColumns;
use super::style::{self, with_alpha};
use super::{RerunError, SceneOptions};
use crate::{Frame, cable};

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
    pub const LOWEST_COVARIANCE: &str = "world/lowest_point/covariance";
    pub const TRAIL_LOWEST_ESTIMATED: &str = "world/trails/lowest_point_estimated";
    pub const TRAIL_LOWEST_DESIRED: &str = "world/trails/lowest_point_desired";
    pub const TRAIL_LOWEST_TRUE: &str = "world/trails/lowest_point_true";
    pub const FORCES_CABLE: &str = "world/forces/cable";
    pub const FORCES_THRUST: &str = "world/forces/thrust";
    pub const LOAD: &str = "world/load";
    pub const LEGEND: &str = "legend";
}

/// The recent positions of one moving point, kept every `step_s` of flight
/// time, drawn with the current position as its head in a few strips, the
/// newest opaque and the oldest faint (the colors are static, per strip).
#[derive(Debug)]
struct Trail {
    columns: EntityColumns,
    color: [u8; 4],
    points: VecDeque<[f32; 3]>,
    capacity: usize,
    step_s: f64,
    last_kept_t: Option<f64>,
}

impl Trail {
    fn new(path: &'static str, color: [u8; 4], trail_seconds: f64) -> Self {
        let capacity = style::TRAIL_POINTS;
        let step_s = trail_seconds / capacity as f64;
        Self { columns: EntityColumns::strips(path), color, points: VecDeque::with_capacity(capacity + 1), capacity, step_s, last_kept_t: None }
    }

    /// The static colors and radii of the strips, newest first.
    fn log_style(&self, rec: &RecordingStream) -> Result<(), RerunError> {
        let steps = style::TRAIL_FADE_STEPS;
        let span = (255 - style::TRAIL_MIN_ALPHA) as usize;
        let colors: Vec<[u8; 4]> = (0..steps).map(|k| with_alpha(self.color, (255 - span * k / steps) as u8)).collect();
        let strips = LineStrips3D::update_fields().with_colors(colors).with_radii([style::TRAIL_RADIUS_M]);
        rec.log_static(self.columns_path(), &strips)?;
        Ok(())
    }

    fn columns_path(&self) -> &'static str {
        self.columns.path()
    }

    /// Add the position at flight time `t` and buffer the trail's row.
    fn push(&mut self, t: f64, sample: i64, head: [f32; 3]) {
        if self.last_kept_t.is_none_or(|last| t - last >= self.step_s * (1.0 - 1e-6)) {
            if self.points.len() == self.capacity {
                self.points.pop_front();
            }
            self.points.push_back(head);
            self.last_kept_t = Some(t);
        }
        let mut pts: Vec<[f32; 3]> = self.points.iter().copied().collect();
        if pts.last() != Some(&head) {
            pts.push(head);
        }
        self.columns.push_strips(t, sample, faded_strips(&pts));
    }
}

/// `pts` (oldest first) cut into up to `TRAIL_FADE_STEPS` contiguous strips
/// sharing their end points, newest strip first.
fn faded_strips(pts: &[[f32; 3]]) -> Vec<Vec<[f32; 3]>> {
    let n = pts.len();
    if n < 2 {
        return Vec::new();
    }
    let steps = style::TRAIL_FADE_STEPS.min(n - 1);
    (0..steps)
        .rev()
        .map(|k| {
            let (start, end) = (k * (n - 1) / steps, (k + 1) * (n - 1) / steps);
            pts[start..=end].to_vec()
        })
        .collect()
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

/// The per-frame 3-D state: the column buffers, trails and counters.
#[derive(Debug)]
pub struct Scene {
    thinning: Thinning,
    cable_points: usize,
    batch_rows: usize,
    thrust_scale: f64,
    cable_force_scale: f64,
    quad_a: EntityColumns,
    quad_b: EntityColumns,
    cable_estimated: EntityColumns,
    cable_true: EntityColumns,
    lowest_estimated: EntityColumns,
    lowest_desired: EntityColumns,
    lowest_true: EntityColumns,
    lowest_covariance: EntityColumns,
    /// Half sizes of the covariance ellipsoid per σ.
    covariance_scale: f64,
    forces_cable: EntityColumns,
    forces_thrust: EntityColumns,
    load: EntityColumns,
    trails: [Trail; 5],
    cable_buffer: Vec<Vec3>,
    /// Rows of the 3-D scene logged so far (one estimated cable each).
    pub frames: u64,
    /// Rows that had a true cable curve.
    pub true_cable_frames: u64,
    rows_buffered: usize,
}

fn f32x3(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Index of each trail in `Scene::trails`.
const TRAIL_A: usize = 0;
const TRAIL_B: usize = 1;
const TRAIL_ESTIMATED: usize = 2;
const TRAIL_DESIRED: usize = 3;
const TRAIL_TRUE: usize = 4;

impl Scene {
    pub fn new(opts: &SceneOptions) -> Self {
        let trail = |path, color| Trail::new(path, color, opts.trail_seconds);
        Self {
            thinning: Thinning::new(opts.rate_hz),
            cable_points: opts.cable_points.max(2),
            batch_rows: opts.scene_batch_rows.max(1),
            thrust_scale: opts.thrust_scale_m_per_n,
            cable_force_scale: opts.cable_force_scale_m_per_n,
            quad_a: EntityColumns::transforms(path::QUAD_A),
            quad_b: EntityColumns::transforms(path::QUAD_B),
            cable_estimated: EntityColumns::strips(path::CABLE_ESTIMATED),
            cable_true: EntityColumns::strips(path::CABLE_TRUE),
            lowest_estimated: EntityColumns::points(path::LOWEST_ESTIMATED),
            lowest_desired: EntityColumns::points(path::LOWEST_DESIRED),
            lowest_true: EntityColumns::points(path::LOWEST_TRUE),
            lowest_covariance: EntityColumns::ellipsoids(path::LOWEST_COVARIANCE),
            covariance_scale: opts.covariance_scale,
            forces_cable: EntityColumns::arrows(path::FORCES_CABLE),
            forces_thrust: EntityColumns::arrows(path::FORCES_THRUST),
            load: EntityColumns::strips(path::LOAD),
            trails: [
                trail(path::TRAIL_A, style::QUAD_A),
                trail(path::TRAIL_B, style::QUAD_B),
                trail(path::TRAIL_LOWEST_ESTIMATED, style::ESTIMATED),
                trail(path::TRAIL_LOWEST_DESIRED, style::DESIRED),
                trail(path::TRAIL_LOWEST_TRUE, style::TRUE),
            ],
            cable_buffer: Vec::with_capacity(opts.cable_points.max(2)),
            frames: 0,
            true_cable_frames: 0,
            rows_buffered: 0,
        }
    }

    /// The static part: world axes (z up), the bodies and axes of the
    /// quadrotors, the style of every entity, and the legend stating the
    /// force scales.
    pub fn log_static(&self, rec: &RecordingStream, opts: &SceneOptions) -> Result<(), RerunError> {
        rec.log_static(path::WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        for (quad, body, color, name) in [(path::QUAD_A, path::BODY_A, style::QUAD_A, "A"), (path::QUAD_B, path::BODY_B, style::QUAD_B, "B")] {
            rec.log_static(quad, &TransformAxes3D::new(style::AXIS_LENGTH_M))?;
            let ellipsoid = Ellipsoids3D::from_half_sizes([style::BODY_HALF_SIZE_M])
                .with_colors([with_alpha(color, 200)])
                .with_fill_mode(FillMode::Solid)
                .with_labels([name]);
            rec.log_static(body, &ellipsoid)?;
        }
        rec.log_static(path::LOAD, &LineStrips3D::update_fields().with_colors([style::LOAD]).with_radii([style::CABLE_RADIUS_M]))?;
        for (path, color) in [(path::CABLE_ESTIMATED, style::ESTIMATED), (path::CABLE_TRUE, style::TRUE)] {
            rec.log_static(path, &LineStrips3D::update_fields().with_colors([color]).with_radii([style::CABLE_RADIUS_M]))?;
        }
        for (path, color) in [(path::LOWEST_ESTIMATED, style::ESTIMATED), (path::LOWEST_DESIRED, style::DESIRED), (path::LOWEST_TRUE, style::TRUE)] {
            rec.log_static(path, &Points3D::update_fields().with_colors([color]).with_radii([style::POINT_RADIUS_M]))?;
        }
        let ellipsoid = Ellipsoids3D::update_fields()
            .with_colors([with_alpha(style::ESTIMATED, 90)])
            .with_fill_mode(FillMode::Solid)
            .with_line_radii([style::TRAIL_RADIUS_M]);
        rec.log_static(path::LOWEST_COVARIANCE, &ellipsoid)?;
        for (path, color) in [(path::FORCES_CABLE, style::CABLE_FORCE), (path::FORCES_THRUST, style::THRUST)] {
            rec.log_static(path, &Arrows3D::update_fields().with_colors([color]).with_radii([style::ARROW_RADIUS_M]))?;
        }
        for trail in &self.trails {
            trail.log_style(rec)?;
        }
        rec.log_static(path::LEGEND, &TextDocument::from_markdown(legend(opts)))?;
        Ok(())
    }

    /// Whether the frame at flight time `t` gets a scene row.
    pub fn due(&mut self, t: f64) -> bool {
        self.thinning.due(t)
    }

    /// Buffer one row of the 3-D scene; send the batch when it is full.
    pub fn push(&mut self, rec: &RecordingStream, frame: &Frame) -> Result<(), RerunError> {
        let (t, n) = (frame.t, frame.sample.index as i64);
        let s = &frame.sample;
        let (pa, pb) = (f32x3(&s.pose_a.position), f32x3(&s.pose_b.position));
        for (columns, pose) in [(&mut self.quad_a, &s.pose_a), (&mut self.quad_b, &s.pose_b)] {
            let q = pose.orientation;
            columns.push_transform(t, n, f32x3(&pose.position), Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]));
        }
        self.trails[TRAIL_A].push(t, n, pa);
        self.trails[TRAIL_B].push(t, n, pb);

        self.cable_buffer.clear();
        cable::estimated_curve_into(frame, self.cable_points, &mut self.cable_buffer);
        self.cable_estimated.push_strips(t, n, [self.cable_buffer.iter().map(f32x3).collect()]);
        if let Some(l) = frame.load {
            // An empty row while nothing hangs, so the box leaves with the load.
            let hook = l.hook_point.filter(|_| l.mass_kg > 0.0);
            self.load.push_strips(t, n, hook.map(|h| load_box(&h)).unwrap_or_default());
        }
        if let Some(curve) = cable::true_curve(frame, self.cable_points) {
            self.cable_true.push_strips(t, n, [curve.iter().map(f32x3).collect()]);
            self.true_cable_frames += 1;
        }

        let estimated = f32x3(&frame.estimate.lowest_point);
        let desired = f32x3(&frame.desired.lowest_point);
        self.lowest_estimated.push_point(t, n, estimated);
        self.lowest_desired.push_point(t, n, desired);
        self.trails[TRAIL_ESTIMATED].push(t, n, estimated);
        self.trails[TRAIL_DESIRED].push(t, n, desired);
        if let Some(p) = s.truth.as_ref().and_then(|truth| truth.lowest_point) {
            self.lowest_true.push_point(t, n, f32x3(&p));
            self.trails[TRAIL_TRUE].push(t, n, f32x3(&p));
        }
        if let Some(c) = &frame.uncertainty.covariance
            && let Some((half_size, q)) = ellipsoid_of(c, self.covariance_scale)
        {
            self.lowest_covariance.push_ellipsoid(t, n, estimated, half_size, q);
        }
        self.push_forces(frame, pa, pb);

        self.frames += 1;
        self.rows_buffered += 1;
        if self.rows_buffered >= self.batch_rows {
            self.send(rec)?;
        }
        Ok(())
    }

    /// The cable's force on each quadrotor and the commanded thrust vector
    /// `f R_d e3`, as arrows from the quadrotors scaled in metres per newton.
    fn push_forces(&mut self, frame: &Frame, pa: [f32; 3], pb: [f32; 3]) {
        let (t, n) = (frame.t, frame.sample.index as i64);
        let e = &frame.estimate;
        let cable = [e.force_a * self.cable_force_scale, e.force_b * self.cable_force_scale].map(|v| f32x3(&v));
        let labels = [format!("cable on A {:.3} N", e.force_a.norm()), format!("cable on B {:.3} N", e.force_b.norm())];
        self.forces_cable.push_arrows(t, n, cable, [pa, pb], labels);

        let thrust = |c: &catenary::ControlOutput| c.attitude_desired * Vec3::new(0.0, 0.0, c.thrust);
        let (ta, tb) = (thrust(&frame.control_a), thrust(&frame.control_b));
        let vectors = [ta * self.thrust_scale, tb * self.thrust_scale].map(|v| f32x3(&v));
        let labels = [format!("thrust A {:.2} N", frame.control_a.thrust), format!("thrust B {:.2} N", frame.control_b.thrust)];
        self.forces_thrust.push_arrows(t, n, vectors, [pa, pb], labels);
    }

    /// Send every buffered row now.
    pub fn send(&mut self, rec: &RecordingStream) -> Result<(), RerunError> {
        for columns in [
            &mut self.quad_a,
            &mut self.quad_b,
            &mut self.cable_estimated,
            &mut self.cable_true,
            &mut self.lowest_estimated,
            &mut self.lowest_desired,
            &mut self.lowest_true,
            &mut self.lowest_covariance,
            &mut self.forces_cable,
            &mut self.forces_thrust,
            &mut self.load,
        ] {
            columns.send(rec)?;
        }
        for trail in &mut self.trails {
            trail.columns.send(rec)?;
        }
        self.rows_buffered = 0;
        Ok(())
    }
}

/// The ellipsoid of covariance `c` (m²): half sizes `scale` × the square
/// roots of its eigenvalues along its eigenvectors (turned into a proper
/// rotation), as (half sizes, rotation). `None` unless finite.
pub fn ellipsoid_of(c: &nalgebra::Matrix3<f64>, scale: f64) -> Option<([f32; 3], Quaternion)> {
    let eigen = nalgebra::SymmetricEigen::new(*c);
    let mut axes = eigen.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    let q = nalgebra::UnitQuaternion::from_matrix(&axes);
    let half = eigen.eigenvalues.map(|l| (scale * l.max(0.0).sqrt()) as f32);
    let finite = half.iter().all(|v| v.is_finite()) && q.coords.iter().all(|v| v.is_finite());
    finite.then(|| ([half.x, half.y, half.z], Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])))
}

/// The load as a small box hanging under the hook, with its hanger: line strips.
fn load_box(hook: &Vec3) -> Vec<Vec<[f32; 3]>> {
    let h = style::LOAD_HALF_SIZE_M;
    let c = f32x3(hook);
    let (top, bottom) = (c[2] - h, c[2] - 3.0 * h);
    let ring = |z: f32| vec![[c[0] - h, c[1] - h, z], [c[0] + h, c[1] - h, z], [c[0] + h, c[1] + h, z], [c[0] - h, c[1] + h, z], [c[0] - h, c[1] - h, z]];
    let mut strips = vec![vec![c, [c[0], c[1], top]], ring(top), ring(bottom)];
    for (dx, dy) in [(-h, -h), (h, -h), (h, h), (-h, h)] {
        strips.push(vec![[c[0] + dx, c[1] + dy, top], [c[0] + dx, c[1] + dy, bottom]]);
    }
    strips
}

/// The legend: what each element is and the scale of the force arrows.
fn legend(opts: &SceneOptions) -> String {
    format!(
        "# catbench flight\n\n\
         * **Quadrotors**: A orange, B blue; body axes x red, y green, z blue ({axis} m long).\n\
         * **Cable**: estimated green (resampled each drawn frame, {n} points, through the ends and the lowest point); true grey (simulated flights).\n\
         * **Lowest point**: estimated green, desired magenta, true grey, with trails of the last {trail} s; \
         the translucent green ellipsoid around the estimate is its first-order 1σ covariance, **drawn ×{cov}**.\n\
         * **Load** (`replay --load`): a red box hanging at the hook while the cable carries it; the cables are then the loaded ones.\n\
         * **Forces**: yellow arrows are the cable's force on each quadrotor, **{cable} m per N**; \
         cyan arrows are the commanded thrust vector f·R_d·e₃, **{thrust} m per N**. Labels give the magnitudes.\n\
         * 3-D scene drawn at {rate} Hz; the plots have every sample. Timelines: `flight_time` (s from t0), `sample` (mocap index).\n",
        axis = style::AXIS_LENGTH_M,
        n = opts.cable_points,
        trail = opts.trail_seconds,
        cable = opts.cable_force_scale_m_per_n,
        thrust = opts.thrust_scale_m_per_n,
        rate = opts.rate_hz,
        cov = opts.covariance_scale,
    )
}
