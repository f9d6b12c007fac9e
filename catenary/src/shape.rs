//! The cable, and its shape between two 3-D points at any heights.

use crate::{CatenaryError, Vec3, G};

/// A cable: its length (metres) and mass (kilograms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Catenary {
    pub length: f64,
    pub mass: f64,
}

/// The hanging cable between end A and end B (general model: unequal heights).
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Catenary parameter a, metres (horizontal tension per unit weight).
    pub a: f64,
    /// End A and end B, metres, world frame.
    pub end_a: Vec3,
    pub end_b: Vec3,
    /// The vertex of the catenary curve (may lie outside the cable), metres.
    pub vertex: Vec3,
    /// Whether the vertex lies between the ends.
    pub vertex_inside: bool,
    /// The cable's lowest point: the vertex if inside, else the lower end.
    pub lowest_point: Vec3,
    /// Depth of the lowest point below the higher end, metres.
    pub sag: f64,
    /// Arc length of the curve from A to B, metres (equals the cable length).
    pub arc_length: f64,
    /// Force of the cable on the body at A and at B, newtons.
    pub force_a: Vec3,
    pub force_b: Vec3,
}

impl Catenary {
    /// Weight per unit length w = m g / ℓ, N/m.
    pub fn weight_per_length(&self) -> f64 {
        self.mass * G / self.length
    }

    /// The shape of this cable hanging between `a` and `b`.
    pub fn between(&self, a: &Vec3, b: &Vec3) -> Result<Shape, CatenaryError> {
        let _ = (a, b);
        todo!()
    }
}

impl Shape {
    /// `n ≥ 2` points along the curve from A to B, metres.
    pub fn sample(&self, n: usize) -> Vec<Vec3> {
        let _ = n;
        todo!()
    }
}
