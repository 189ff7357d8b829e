//! What the Meka loop remembers of perception's target from frame to frame, for
//! `ct_vision_tof::track` to continue it through the hand's occlusion: the last target the
//! cylinder search accepted or continued, once confirmed.
//!
//! A target is confirmed when the search accepted it in [`CONFIRMATIONS`] perceived frames in
//! a row, each within [`SAME_M`] of the one before: one acceptance of a look-alike (a bottle
//! entering the view, its neck beyond the border) starts nothing. A continued (tracked)
//! target keeps its count; a frame in between without an acceptance or continuation (nothing,
//! or a fusion-stage target) breaks the run of acceptances, but a confirmed target is still
//! given to perception for up to [`MAX_GAP_FRAMES`] frame periods after it was last seen.

use ct_types::Vec3;
use ct_vision_tof::{Target, TargetSource};

/// Acceptances in a row that confirm a target.
pub const CONFIRMATIONS: usize = 2;

/// Targets of consecutive frames this close are one, metres (the belt moves the Meka cell's
/// target 5 mm a frame).
pub const SAME_M: f64 = 0.04;

/// Frame periods after it was last seen that a confirmed target is still given to
/// perception: at 10 Hz, 0.3 s, in which the belt moves it 1.5 cm, half the track's gate.
pub const MAX_GAP_FRAMES: u64 = 3;

/// The loop's memory of the target.
#[derive(Clone, Debug, Default)]
pub struct TargetMemory {
    /// The last target accepted or continued, the frame it came from, and the acceptances
    /// in a row that led to it.
    last: Option<(u64, Target, usize)>,
}

impl TargetMemory {
    /// The target to give perception for frame `frame` (a count of frame periods since the
    /// episode's start), if a confirmed one was seen recently enough.
    pub fn previous(&self, frame: u64) -> Option<&Target> {
        self.last
            .as_ref()
            .filter(|(at, _, n)| *n >= CONFIRMATIONS && frame.saturating_sub(*at) <= MAX_GAP_FRAMES)
            .map(|(_, t, _)| t)
    }

    /// Records what perception reported for frame `frame`. A frame without an acceptance or
    /// continuation changes nothing here: the next acceptance, no longer in the frame right
    /// after the last, starts a new run, and a confirmed target ages out in [`Self::previous`].
    pub fn update(&mut self, frame: u64, target: Option<&Target>) {
        let Some(tg) = target.filter(|t| matches!(t.source, TargetSource::Ransac | TargetSource::Tracked)) else {
            return;
        };
        let n = match (&self.last, tg.source) {
            (Some((at, prev, n)), TargetSource::Ransac) if *at + 1 == frame && (Vec3::from(prev.centre) - Vec3::from(tg.centre)).norm() <= SAME_M => n + 1,
            (_, TargetSource::Ransac) => 1,
            (Some((_, _, n)), _) => *n,
            (None, _) => 0,
        };
        self.last = Some((frame, tg.clone(), n));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(x: f64, source: TargetSource) -> Target {
        Target { centre: [x, 0.0, 0.8], axis: [0.0, -1.0, 0.0], radius_m: 0.03, height_m: 0.12, source, points: 100, score: None, region: None }
    }

    #[test]
    fn two_acceptances_in_a_row_at_one_place_confirm_and_a_continued_target_keeps_it() {
        let mut m = TargetMemory::default();
        m.update(0, Some(&target(0.0, TargetSource::Ransac)));
        assert!(m.previous(1).is_none(), "one acceptance confirms nothing");
        m.update(1, Some(&target(0.005, TargetSource::Ransac)));
        assert_eq!(m.previous(2).map(|t| t.centre[0]), Some(0.005));
        m.update(2, Some(&target(0.01, TargetSource::Tracked)));
        m.update(3, None);
        m.update(4, None);
        // Still given three frame periods after it was last seen (frame 2), not four.
        assert!(m.previous(5).is_some() && m.previous(6).is_none());
    }

    #[test]
    fn acceptances_apart_in_time_or_place_or_broken_by_a_fusion_target_do_not_confirm() {
        // Frames 0 and 2, a frame without a target between.
        let mut m = TargetMemory::default();
        m.update(0, Some(&target(0.0, TargetSource::Ransac)));
        m.update(1, None);
        m.update(2, Some(&target(0.0, TargetSource::Ransac)));
        assert!(m.previous(3).is_none());
        // A fusion-stage target between.
        let mut m = TargetMemory::default();
        m.update(0, Some(&target(0.0, TargetSource::Ransac)));
        m.update(1, Some(&target(0.0, TargetSource::Fusion)));
        m.update(2, Some(&target(0.0, TargetSource::Ransac)));
        assert!(m.previous(3).is_none());
        // Two places.
        let mut m = TargetMemory::default();
        m.update(0, Some(&target(0.0, TargetSource::Ransac)));
        m.update(1, Some(&target(0.2, TargetSource::Ransac)));
        assert!(m.previous(2).is_none());
        // A look-alike accepted once where a confirmed target was lost long ago starts afresh.
        let mut m = TargetMemory::default();
        m.update(0, Some(&target(0.0, TargetSource::Ransac)));
        m.update(1, Some(&target(0.0, TargetSource::Ransac)));
        m.update(9, Some(&target(0.0, TargetSource::Ransac)));
        assert!(m.previous(10).is_none());
        // A tracked target never starts a memory.
        let mut m = TargetMemory::default();
        m.update(0, Some(&target(0.0, TargetSource::Tracked)));
        assert!(m.previous(1).is_none());
    }
}
