//! Colors and sizes of the Rerun scene, in one place so the 3-D view and the
//! plots agree (quadrotor A orange, B blue; estimated green, desired magenta,
//! true grey; errors red).

/// RGBA colors.
pub const QUAD_A: [u8; 4] = [255, 140, 0, 255];
pub const QUAD_B: [u8; 4] = [30, 144, 255, 255];
pub const ESTIMATED: [u8; 4] = [40, 200, 90, 255];
pub const DESIRED: [u8; 4] = [220, 60, 210, 255];
pub const TRUE: [u8; 4] = [190, 190, 190, 255];
pub const ERROR: [u8; 4] = [235, 80, 60, 255];
/// Force arrows: the cable's pull, and the commanded thrust.
pub const CABLE_FORCE: [u8; 4] = [250, 210, 40, 255];
pub const THRUST: [u8; 4] = [120, 220, 255, 255];
/// The hooked load.
pub const LOAD: [u8; 4] = [230, 50, 50, 255];

/// Half sizes of a quadrotor's body ellipsoid, metres (x, y forward/left; z up).
pub const BODY_HALF_SIZE_M: [f32; 3] = [0.12, 0.12, 0.035];
/// Length of the drawn body axes, metres.
pub const AXIS_LENGTH_M: f32 = 0.25;
/// Half the side of the box drawn for the load, metres.
pub const LOAD_HALF_SIZE_M: f32 = 0.03;
/// Radii, metres.
pub const CABLE_RADIUS_M: f32 = 0.008;
pub const TRAIL_RADIUS_M: f32 = 0.004;
pub const POINT_RADIUS_M: f32 = 0.03;
pub const ARROW_RADIUS_M: f32 = 0.008;

/// A trail keeps this many past positions (spread over its length in time).
pub const TRAIL_POINTS: usize = 20;
/// A trail is drawn as this many strips, oldest faintest.
pub const TRAIL_FADE_STEPS: usize = 4;
/// Alpha of the oldest trail strip (the newest is opaque).
pub const TRAIL_MIN_ALPHA: u8 = 40;

/// `color` with its alpha replaced.
pub fn with_alpha(color: [u8; 4], alpha: u8) -> [u8; 4] {
    [color[0], color[1], color[2], alpha]
}
