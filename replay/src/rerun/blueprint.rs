//! The default layout: the 3-D scene on the left, and on the right one row
//! per axis (x, y, z, ψ, s) with desired vs estimated (and true) beside the
//! error, over the legend. Sent with the recording as its default blueprint,
//! so a user's own layout changes are kept until they reset it.

use rerun::blueprint::{Blueprint, ContainerLike, Horizontal, Spatial3DView, TextDocumentView, TimePanel, TimeSeriesView, Vertical};

use super::scene::path;
use super::series::AXES;

/// Human names of the axes, in the order of [`AXES`].
const AXIS_TITLES: [&str; 5] = ["x_C (m)", "y_C (m)", "z_C (m)", "ψ (rad)", "s (m)"];

/// The default blueprint of a catbench recording.
pub fn default_blueprint() -> Blueprint {
    let scene = Spatial3DView::new("scene").with_origin(format!("/{}", path::WORLD));
    let mut rows: Vec<ContainerLike> = AXES
        .iter()
        .zip(AXIS_TITLES)
        .map(|(axis, title)| {
            let tracking = TimeSeriesView::new(format!("{title}: desired vs estimated")).with_origin(format!("/series/{axis}"));
            let error = TimeSeriesView::new(format!("{title}: error")).with_origin(format!("/errors/{axis}"));
            Horizontal::new([tracking.into(), error.into()]).into()
        })
        .collect();
    rows.push(TextDocumentView::new("legend").with_origin(format!("/{}", path::LEGEND)).into());
    let plots = Vertical::new(rows).with_row_shares([1.0, 1.0, 1.0, 1.0, 1.0, 0.8]);
    let root = Horizontal::new([scene.into(), plots.into()]).with_column_shares([3.0, 2.0]);
    Blueprint::new(root).with_auto_views(false).with_time_panel(TimePanel::new().with_timeline(super::TIMELINE_FLIGHT_TIME))
}
