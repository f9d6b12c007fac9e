//! Synthetic flight logs for tests and benchmarks: a reference trajectory
//! flown perfectly (the quadrotors exactly at the mapped setpoints), seen
//! by mocap with Gaussian position noise, written as a catbench log through
//! record's [`LogWriter`] — A's and B's poses, and optionally the setpoint,
//! and the ground truth on `/sim/…` (the cable between the true positions).
//!
//! Not a simulator (that is `datasets`): no dynamics, so it is fast enough
//! to write an hour-long 120 Hz flight in a second or two.

use std::path::Path;

use catenary::{Catenary, EstimatorKind, Vec3, estimate, map_setpoint};
use nalgebra::{UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use record::msg::{self, Header, RosMessage};
use record::topics::{self, METADATA_NAME, WORLD_FRAME};
use record::{LogWriter, Params, RecordError, WriterOptions};

/// What to write.
pub struct SyntheticFlight {
    pub reference: Box<dyn catenary::Reference>,
    pub cable: Catenary,
    pub duration_s: f64,
    /// Mocap rate, Hz.
    pub rate_hz: f64,
    /// Standard deviation of the mocap position noise per axis, metres.
    pub noise_m: f64,
    /// B's stamps lag A's by this much, ns (0: the same mocap frame).
    pub b_offset_ns: i64,
    /// Stamp of the first sample, ns since the epoch.
    pub t0_ns: i64,
    pub seed: u64,
    /// Write `/catenary/setpoint` at each A stamp.
    pub setpoints: bool,
    /// Write `/sim/lowest_point`, `/sim/cf_a/pose`, `/sim/cf_b/pose`.
    pub truth: bool,
    /// Write cable length and mass into the `catbench` metadata record.
    pub params: bool,
    /// The header stamps of the poses and setpoints (the log times are always the real ones).
    pub header_stamps: HeaderStamps,
}

/// What a driver puts in the header stamps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeaderStamps {
    /// The time of the mocap frame (as the log time).
    #[default]
    Real,
    /// Zero, always (a driver that never sets them).
    Zero,
    /// This one stamp, always, ns.
    Constant(i64),
}

impl HeaderStamps {
    fn of(self, real: i64) -> i64 {
        match self {
            HeaderStamps::Real => real,
            HeaderStamps::Zero => 0,
            HeaderStamps::Constant(ns) => ns,
        }
    }
}

impl SyntheticFlight {
    /// The paper's flower (ℓ = 2 m, 7.6 g), 120 Hz, 0.5 mm noise, B 3 ms behind A.
    pub fn flower(duration_s: f64) -> Self {
        SyntheticFlight {
            reference: datasets::builtin("flower").expect("flower is built in"),
            cable: Catenary { length: 2.0, mass: 0.0076 },
            duration_s,
            rate_hz: 120.0,
            noise_m: 5e-4,
            b_offset_ns: 3_000_000,
            t0_ns: 1_700_000_000_000_000_000,
            seed: 7,
            setpoints: true,
            truth: true,
            params: true,
            header_stamps: HeaderStamps::Real,
        }
    }
}

/// Seeded Gaussian mocap noise (ChaCha8, as the simulator's mocap).
struct Noise(ChaCha8Rng);

impl Noise {
    fn vec3(&mut self, sigma: f64) -> Vec3 {
        let mut normal = || -> f64 { self.0.sample(StandardNormal) };
        Vec3::new(normal(), normal(), normal()) * sigma
    }
}

/// Writes `flight` to `path`; returns the number of A samples.
pub fn write_log(path: &Path, flight: &SyntheticFlight) -> Result<u64, RecordError> {
    let mut w = LogWriter::create(path, &WriterOptions::default())?;
    let mut params = Params::new();
    params.scenario = Some(flight.reference.name().to_string());
    if flight.params {
        params.cable_length = Some(flight.cable.length);
        params.cable_mass = Some(flight.cable.mass);
    }
    w.write_metadata(METADATA_NAME, params.to_metadata())?;
    let pose_a = w.channel_for::<msg::PoseStamped>(topics::POSE_A)?;
    let pose_b = w.channel_for::<msg::PoseStamped>(topics::POSE_B)?;
    let setpoint = w.channel_for::<msg::CatenarySetpoint>(topics::CATENARY_SETPOINT)?;
    let sim_lp = w.channel_for::<msg::PointStamped>(topics::SIM_LOWEST_POINT)?;
    let sim_a = w.channel_for::<msg::PoseStamped>(topics::SIM_POSE_A)?;
    let sim_b = w.channel_for::<msg::PoseStamped>(topics::SIM_POSE_B)?;
    let mut noise = Noise(ChaCha8Rng::seed_from_u64(flight.seed));
    let mut buf = Vec::with_capacity(256);
    let mut put = |w: &mut LogWriter, ch: u16, stamp: i64, m: &dyn Fn(&mut Vec<u8>) -> Result<(), RecordError>| {
        buf.clear();
        m(&mut buf)?;
        w.write(ch, 0, stamp as u64, stamp as u64, &buf)
    };
    fn enc<T: RosMessage>(m: &T) -> impl Fn(&mut Vec<u8>) -> Result<(), RecordError> + '_ {
        move |b| record::cdr::encode_into(m, b)
    }
    let n = (flight.duration_s * flight.rate_hz).floor() as u64;
    let period_ns = 1e9 / flight.rate_hz;
    for k in 0..n {
        let stamp = flight.t0_ns + (k as f64 * period_ns).round() as i64;
        let t = (stamp - flight.t0_ns) as f64 * 1e-9;
        let sp = flight.reference.setpoint(t);
        let (qa, qb) = map_setpoint(&flight.cable, &sp).map_err(|e| RecordError::Write(format!("synthetic flight at t = {t} s: {e}")))?;
        let att = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), sp.yaw);
        let h = Header::new(stamp, WORLD_FRAME);
        let header = Header::new(flight.header_stamps.of(stamp), WORLD_FRAME);
        put(&mut w, pose_a, stamp, &enc(&msg::PoseStamped::new(header.clone(), qa.position + noise.vec3(flight.noise_m), att)))?;
        if flight.setpoints {
            put(&mut w, setpoint, stamp, &enc(&msg::CatenarySetpoint::new(header, &sp)))?;
        }
        if flight.truth {
            let truth = estimate(EstimatorKind::General, &flight.cable, &qa.position, &qb.position)
                .map_err(|e| RecordError::Write(format!("synthetic flight at t = {t} s: {e}")))?;
            put(&mut w, sim_lp, stamp, &enc(&msg::PointStamped::new(h.clone(), truth.lowest_point)))?;
            put(&mut w, sim_a, stamp, &enc(&msg::PoseStamped::new(h.clone(), qa.position, att)))?;
            put(&mut w, sim_b, stamp, &enc(&msg::PoseStamped::new(h.clone(), qb.position, att)))?;
        }
        // B, seen `b_offset_ns` later: where the trajectory puts it then.
        let stamp_b = stamp + flight.b_offset_ns;
        let tb = (stamp_b - flight.t0_ns) as f64 * 1e-9;
        let (_, qb_later) =
            map_setpoint(&flight.cable, &flight.reference.setpoint(tb)).map_err(|e| RecordError::Write(format!("synthetic flight at t = {tb} s: {e}")))?;
        let hb = Header::new(flight.header_stamps.of(stamp_b), WORLD_FRAME);
        put(&mut w, pose_b, stamp_b, &enc(&msg::PoseStamped::new(hb, qb_later.position + noise.vec3(flight.noise_m), att)))?;
    }
    w.finish()?;
    Ok(n)
}
