//! The catenary between two points as `catbench shape --json` gives it:
//! the parameter, the lowest point, the sag, the end forces and the
//! lowest point's Jacobian, or for a loaded cable the hook and its arcs.
//! The library call the CLI makes, so a script gets the same object.

use catenary::{Catenary, Load, LoadedShape, LowestPointJacobian, Shape, Vec3};
use serde_json::json;

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

pub fn as_json(cable: &Catenary, shape: &Shape, newtons: bool, points: Option<&[Vec3]>) -> serde_json::Value {
    let mut out = json!({
        "a": shape.a,
        "vertex_inside": shape.vertex_inside,
        "lowest_point": arr(&shape.lowest_point),
        "vertex": arr(&shape.vertex),
        "sag": shape.sag,
        "force_a": arr(&shape.force_a),
        "force_b": arr(&shape.force_b),
        "force_unit": if newtons { "N" } else { "per_unit_weight" },
        "length": cable.length,
        "mass": if newtons { json!(cable.mass) } else { serde_json::Value::Null },
        "span": shape.span,
        "arc_length": shape.arc_length,
    });
    // Defined wherever the shape is, unless an entry overflows (cables folded beyond ξ ≈ 350).
    out["jacobian"] = shape.lowest_point_jacobian(cable.length).map_or(serde_json::Value::Null, |j| jacobian_json(&j));
    if let Some(points) = points {
        out["points"] = json!(points.iter().map(arr).collect::<Vec<_>>());
    }
    out
}

/// ∂ lowest point / ∂ A, ∂ B (rows the lowest point's x, y, z; columns the
/// end's x, y, z) and / ∂ℓ, all m/m.
fn jacobian_json(j: &LowestPointJacobian) -> serde_json::Value {
    let rows = |m: &nalgebra::Matrix3<f64>| (0..3).map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]).collect::<Vec<_>>();
    json!({
        "d_lowest_point_d_a": rows(&j.d_a),
        "d_lowest_point_d_b": rows(&j.d_b),
        "d_lowest_point_d_length": arr(&j.d_length),
    })
}

/// The arc that holds the loaded cable's lowest point, when that point is
/// not the hook.
fn lowest_arc(shape: &LoadedShape) -> Option<&Shape> {
    shape.arcs.iter().find(|arc| arc.arc_length > 0.0 && arc.lowest_point == shape.lowest_point && arc.vertex_inside)
}

/// Today's keys (a, lowest point, forces …) for the loaded cable, plus
/// `hook` and `hook_arc_length`. `vertex` is the vertex of the arc holding
/// the lowest point, or the hook when the hook is the lowest point.
pub fn loaded_json(cable: &Catenary, load: &Load, shape: &LoadedShape, points: Option<&[Vec3]>) -> serde_json::Value {
    let ends_low = shape.end_a.z.min(shape.end_b.z);
    let inside = shape.lowest_point.z < ends_low;
    let vertex = lowest_arc(shape).map_or(shape.hook, |arc| arc.vertex);
    let mut out = json!({
        "a": shape.a,
        "vertex_inside": inside,
        "lowest_point": arr(&shape.lowest_point),
        "vertex": arr(&vertex),
        "sag": shape.end_a.z.max(shape.end_b.z) - shape.lowest_point.z,
        "force_a": arr(&shape.force_a),
        "force_b": arr(&shape.force_b),
        "force_unit": "N",
        "length": cable.length,
        "mass": cable.mass,
        "span": (shape.end_b - shape.end_a).xy().norm(),
        "arc_length": shape.arcs[0].arc_length + shape.arcs[1].arc_length,
        "load_mass": load.mass,
        "hook_kind": load.hook.kind(),
        "hook": arr(&shape.hook),
        "hook_arc_length": shape.hook_arc_length,
    });
    if let Some(points) = points {
        out["points"] = json!(points.iter().map(arr).collect::<Vec<_>>());
    }
    out
}
