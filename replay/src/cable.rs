//! The drawn cable of a frame, one curve for every view: the Rerun strip,
//! the `/catenary/state` curve and the `/catenary/marker` line strip of
//! `--mcap`, and a live publisher's marker ([`cable_marker`]).
//!
//! The curve is the estimate's catenary sampled by `catenary::Shape::sample`
//! (the loaded cable's, `LoadedShape::sample`, while a load hangs), so the
//! ends and the estimated lowest point are among its points, bit for bit:
//! the drawn cable passes through the drawn lowest point.

use catenary::{Catenary, Hook, Load, Vec3};
use record::msg::{self, Header};
use record::topics::WORLD_FRAME;

use crate::Frame;

/// The load the frame hangs on the cable, if any.
pub fn hung_load(frame: &Frame) -> Option<Load> {
    let l = frame.load.filter(|l| l.mass_kg > 0.0)?;
    Some(Load { mass: l.mass_kg, hook: l.hook.unwrap_or(Hook::Sliding) })
}

/// The estimated cable of `frame`, about `points` points from A to B,
/// metres, appended to `out`: the loaded cable while a load hangs (the
/// unloaded estimate in the unlikely case that no loaded catenary fits),
/// else the estimate's shape.
pub fn estimated_curve_into(frame: &Frame, points: usize, out: &mut Vec<Vec3>) {
    let shape = &frame.estimate.shape;
    if let Some(load) = hung_load(frame) {
        // The step's own cable and ends give back its loaded estimate, bit for bit.
        let cable = frame.load.and_then(|l| l.cable).unwrap_or_else(|| cable_of(frame));
        match cable.between_loaded(&shape.end_a, &shape.end_b, &load) {
            Ok(loaded) => return out.extend(loaded.sample(points)),
            Err(err) => tracing::debug!("no loaded cable at t = {:.3} s: {err}", frame.t),
        }
    }
    shape.sample_into(points, out);
}

/// [`estimated_curve_into`] into a new vector.
pub fn estimated_curve(frame: &Frame, points: usize) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(points + 4);
    estimated_curve_into(frame, points, &mut out);
    out
}

/// The cable of the frame's estimate when the frame does not say: its
/// length (the shape's arc length) and its mass (from the weight its
/// unloaded end forces carry).
pub fn cable_of(frame: &Frame) -> Catenary {
    let shape = &frame.estimate.shape;
    Catenary { length: shape.arc_length, mass: -(shape.force_a.z + shape.force_b.z) / catenary::G }
}

/// The true cable curve in a simulated flight: the catenary of the
/// estimate's cable between the true positions of A and B, loaded with the
/// frame's load when one hangs. `None` without ground truth, or where no
/// catenary fits (a taut cable).
pub fn true_curve(frame: &Frame, points: usize) -> Option<Vec<Vec3>> {
    let truth = frame.sample.truth.as_ref()?;
    let (a, b) = (truth.position_a?, truth.position_b?);
    let cable = frame.load.and_then(|l| l.cable).unwrap_or_else(|| cable_of(frame));
    let curve = match hung_load(frame) {
        Some(load) => cable.between_loaded(&a, &b, &load).map(|l| l.sample(points)),
        None => cable.between(&a, &b).map(|s| s.sample(points)),
    };
    curve.map_err(|err| tracing::debug!("no true cable at t = {:.3} s: {err}", frame.t)).ok()
}

/// The frame's estimated cable as a `visualization_msgs/msg/Marker`
/// `LINE_STRIP` in frame `world`, stamped with the sample's stamp (what
/// `--mcap` writes on `/catenary/marker`; a live publisher sends the same).
pub fn cable_marker(frame: &Frame, points: usize) -> msg::Marker {
    msg::Marker::cable(Header::new(frame.sample.stamp_ns, WORLD_FRAME), &estimated_curve(frame, points))
}
