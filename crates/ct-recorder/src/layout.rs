//! The viewer layout sent with every recording: a Rerun blueprint made from what the
//! episode logged, so that every cell gets the same arrangement without a line of its own —
//! a large 3-D view of the cell on the left; on the right the sensor images side by side,
//! each with its overlays, above the scores' time series and the text log.
//!
//! The 3-D view shows the bodies, plans, paths, boxes and the cameras' frusta, and of the
//! images only the measured depth (as the point cloud the viewer makes of a depth image
//! under a pinhole); grey, scalar and label images, and ground-truth depth (`true_*`), are
//! left to their 2-D views.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial2DView, Spatial3DView, TextLogView, TimePanel, TimeSeriesView, Vertical};

/// What kind of image an entity holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ImageKind {
    /// Grey, scalar or label images: 2-D only.
    Flat,
    /// A depth image: also a point cloud in 3-D, unless it is ground truth.
    Depth,
}

/// The entities a recording has logged that the layout arranges, in first-logged order.
#[derive(Debug, Default)]
pub(crate) struct Logged {
    images: Vec<(String, ImageKind)>,
    scores: bool,
    text: bool,
}

impl Logged {
    pub(crate) fn image(&mut self, path: &str, kind: ImageKind) {
        if !self.images.iter().any(|(p, _)| p == path) {
            self.images.push((path.to_string(), kind));
        }
    }

    pub(crate) fn score(&mut self) {
        self.scores = true;
    }

    pub(crate) fn text(&mut self) {
        self.text = true;
    }

    /// Whether anything was logged that the layout places.
    pub(crate) fn is_empty(&self) -> bool {
        self.images.is_empty() && !self.scores && !self.text
    }

    /// Query expressions of the 3-D view: the world, less the images it should not draw.
    pub(crate) fn world_contents(&self) -> Vec<String> {
        let mut q = vec!["+ $origin/**".to_string()];
        for (path, kind) in &self.images {
            let truth = path.rsplit('/').next().is_some_and(|leaf| leaf.starts_with("true_"));
            if *kind == ImageKind::Flat || truth {
                q.push(format!("- {path}/**"));
            }
        }
        q
    }

    /// A 2-D view's title: the image's name, with its camera's when the sensor names its
    /// cameras (`left/image`; `near` for the depth-from-defocus sensor's one `camera`).
    fn title(path: &str) -> String {
        let mut parts = path.rsplit('/');
        match (parts.next(), parts.next()) {
            (Some(leaf), Some("camera")) => leaf.to_string(),
            (Some(leaf), Some(camera)) => format!("{camera}/{leaf}"),
            _ => path.to_string(),
        }
    }

    /// The blueprint.
    pub(crate) fn blueprint(&self) -> Blueprint {
        let world: ContainerLike = Spatial3DView::new("cell").with_origin("world").with_contents(self.world_contents()).into();
        let images: Vec<ContainerLike> = self.images.iter().map(|(path, _)| Spatial2DView::new(Self::title(path)).with_origin(path.as_str()).into()).collect();
        let mut lower: Vec<ContainerLike> = Vec::new();
        if self.scores {
            lower.push(TimeSeriesView::new("scores").with_origin("scores").into());
        }
        if self.text {
            lower.push(TextLogView::new("log").with_origin("log").into());
        }
        let mut right: Vec<ContainerLike> = Vec::new();
        let mut shares = Vec::new();
        if !images.is_empty() {
            // Two columns up to four images, three beyond.
            let columns = if images.len() <= 4 { 2 } else { 3 };
            right.push(if images.len() == 1 { images.into_iter().next().expect("one") } else { Grid::new(images).with_grid_columns(columns).into() });
            shares.push(3.0);
        }
        if !lower.is_empty() {
            right.push(Horizontal::new(lower).into());
            shares.push(1.0);
        }
        let root: ContainerLike = if right.is_empty() { world } else { Horizontal::new([world, Vertical::new(right).with_row_shares(shares).into()]).with_column_shares([3.0, 2.0]).into() };
        // The side panels folded away, for the views; the time panel folded to its play bar.
        Blueprint::new(root)
            .with_auto_layout(false)
            .with_auto_views(false)
            .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
            .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed).with_timeline(crate::SIM_TIME))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_world_view_keeps_measured_depth_and_leaves_flat_images_and_truth_to_2d_views() {
        let mut l = Logged::default();
        l.image("world/sensors/bb2/left/image", ImageKind::Flat);
        l.image("world/sensors/bb2/left/stereo_depth", ImageKind::Depth);
        l.image("world/sensors/bb2/left/true_depth", ImageKind::Depth);
        l.image("world/sensors/bb2/left/image", ImageKind::Flat);
        let q = l.world_contents();
        assert_eq!(q, ["+ $origin/**", "- world/sensors/bb2/left/image/**", "- world/sensors/bb2/left/true_depth/**"]);
        assert_eq!(l.images.len(), 3, "an image logged twice is one view");
        assert_eq!(Logged::title("world/sensors/bb2/left/image"), "left/image");
        assert_eq!(Logged::title("world/sensors/dfd/camera/near"), "near");
        assert!(!l.is_empty());
        assert!(Logged::default().is_empty());
    }
}
