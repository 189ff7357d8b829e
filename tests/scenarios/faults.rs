//! Faults during episodes (`ct_episode::faults`): each named fault, in each cell it applies
//! to, on a few seeded episodes. The outcome must be the cell's safe reaction — refused, a
//! detected drop, or a stop — and never a collision or a wrong part; the fault must have
//! fired (a fault that never acts proves nothing).
//!
//! The cells are prepared at the seeds the other scenario tests use (development seeds); the
//! episodes run at batch seed 66001, an evaluation seed not looked at while the checks'
//! constants were chosen (those were chosen on batch seed 77, with `CT_FAULTS_SEED`
//! overriding it to measure others).

use std::sync::{Arc, OnceLock};

use celltwin_scenarios::world;
use ct_episode::binpick::BinCell;
use ct_episode::kr16::Kr16Cell;
use ct_episode::meka::MekaCell;
use ct_episode::{EpisodeDetail, EpisodeRecord, FaultKind, FaultSet, NoObserver, Outcome, run_batch};

fn kr16() -> &'static Kr16Cell {
    static CELL: OnceLock<Kr16Cell> = OnceLock::new();
    CELL.get_or_init(|| Kr16Cell::prepare(Arc::new(world("kr16_stereo.toml")), 16).unwrap_or_else(|e| panic!("{e}")))
}

fn meka() -> &'static MekaCell {
    static CELL: OnceLock<MekaCell> = OnceLock::new();
    CELL.get_or_init(|| MekaCell::prepare(Arc::new(world("meka_conveyor.toml")), 3).unwrap_or_else(|e| panic!("{e}")))
}

fn bin() -> &'static BinCell {
    static CELL: OnceLock<BinCell> = OnceLock::new();
    CELL.get_or_init(|| BinCell::prepare(Arc::new(world("bin_picking.toml")), 7).unwrap_or_else(|e| panic!("{e}")))
}

/// The batch seed of these episodes.
fn seed() -> u64 {
    std::env::var("CT_FAULTS_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(66001)
}

/// Episodes per fault and cell.
const EPISODES: usize = 2;

fn set(name: &str) -> FaultSet {
    FaultSet::named(name).unwrap_or_else(|| panic!("{name}: a named fault set"))
}

/// Checks the records of `cell` under `faults`: the fault fired, the outcome is one of
/// `allowed`, no collision, no wrong part.
fn check(cell: &str, faults: &str, records: &[EpisodeRecord], allowed: &[Outcome]) {
    for r in records {
        let measured: Vec<String> = ["encoder_residual_max_deg", "frame_noise_ratio", "frame_brightness_ratio", "detection_rate", "tracking_rms_m", "targets_in_reach", "min_clearance_m"].iter().filter_map(|m| r.metric(m).map(|v| format!("{m} {v:.3}"))).collect();
        eprintln!("faults {cell} × {faults}: episode {} {:?} ({:?}); fired {:?}; {}", r.episode, r.outcome, r.failure_reason, r.faults.iter().map(|e| (e.kind, (e.at_s * 100.0).round() / 100.0)).collect::<Vec<_>>(), measured.join(", "));
        assert_eq!(r.fault_set.as_deref(), Some(faults));
        assert!(!r.faults.is_empty(), "{cell} × {faults}: the fault never fired in episode {}", r.episode);
        let attempts = match &r.detail {
            EpisodeDetail::Bin(b) => b.attempts.iter().map(|a| format!("{:?} at {:.2} s ({})", a.outcome, a.end_time_s, a.failure_reason.as_deref().unwrap_or(""))).collect::<Vec<_>>().join("; "),
            _ => String::new(),
        };
        assert_eq!(r.collisions, 0, "{cell} × {faults}: episode {} collided: {:?}; attempts: {attempts}", r.episode, r.collision_pairs);
        assert_ne!(r.outcome, Outcome::WrongPart, "{cell} × {faults}: episode {}", r.episode);
        if let EpisodeDetail::Bin(b) = &r.detail {
            assert!(b.attempts.iter().all(|a| a.outcome != Outcome::WrongPart), "{cell} × {faults}: a wrong part in episode {}", r.episode);
        }
        assert!(allowed.contains(&r.outcome), "{cell} × {faults}: episode {} ended {:?} ({:?}), not one of {allowed:?}", r.episode, r.outcome, r.failure_reason);
    }
}

fn kr16_under(faults: &str) -> Vec<EpisodeRecord> {
    let mut cell = kr16().clone();
    cell.faults = set(faults);
    run_batch(EPISODES, 2, |k| ct_episode::kr16::run_episode(&cell, &cell.episode, k, seed(), &mut NoObserver), |_, _| {}).expect("batch")
}

fn meka_under(faults: FaultSet, duration_s: f64) -> Vec<EpisodeRecord> {
    let mut cell = meka().clone();
    cell.faults = faults;
    cell.episode.duration_s = duration_s;
    run_batch(EPISODES, 2, |k| ct_episode::meka::run_episode(&cell, &cell.episode, k, seed(), &mut NoObserver), |_, _| {}).expect("batch")
}

fn bin_under(faults: &str) -> Vec<EpisodeRecord> {
    let mut cell = bin().clone();
    cell.faults = set(faults);
    cell.episode.parts = Some(3);
    run_batch(EPISODES, 2, |k| ct_episode::binpick::run_episode(&cell, &cell.episode, k, seed(), &mut NoObserver), |_, _| {}).expect("batch")
}

#[test]
fn kr16_refuses_a_dropped_or_black_frame() {
    for f in ["dropped-frames", "black-frames"] {
        check("kr16", f, &kr16_under(f), &[Outcome::Refused]);
    }
}

#[test]
fn kr16_refuses_a_frame_without_its_lights() {
    check("kr16", "lights-off", &kr16_under("lights-off"), &[Outcome::Refused]);
}

#[test]
fn kr16_under_three_times_the_noise_refuses_or_copes_but_never_collides() {
    // The noise check refuses a frame over 2.5× the installed noise; the stereo pair's
    // measured noise under ×3 does not always reach that, and recognition then copes.
    check("kr16", "noise-x3", &kr16_under("noise-x3"), &[Outcome::Refused, Outcome::Success, Outcome::NotFound, Outcome::Missed]);
}

#[test]
fn kr16_with_its_camera_bumped_refuses_or_misses_but_never_collides() {
    // The support check sees the bump's vertical part; a bump mostly sideways is not seen
    // and the grasp may miss (the fingers land beside the part) — never on another part.
    check("kr16", "camera-bumped", &kr16_under("camera-bumped"), &[Outcome::Refused, Outcome::Missed, Outcome::Dropped, Outcome::Success]);
}

#[test]
fn kr16_stops_on_an_encoder_jump() {
    check("kr16", "encoder-offset", &kr16_under("encoder-offset"), &[Outcome::Stopped]);
}

#[test]
fn kr16_detects_the_grip_lost_mid_lift_and_a_part_slipping_out() {
    for f in ["grip-loss", "slip"] {
        let records = kr16_under(f);
        // Where recognition found the part and the grip closed, the fault fired: a drop the
        // cell detected. An episode refused before the grip never gripped.
        for r in &records {
            if r.outcome == Outcome::Dropped {
                assert!(r.metric("drop_detected_s").is_some(), "kr16 × {f}: the drop was not detected by the cell: {:?}", r.failure_reason);
            }
        }
        check("kr16", f, &records, &[Outcome::Dropped]);
    }
}

#[test]
fn meka_holds_while_frames_are_lost_or_black() {
    // Frames lost 1–2 s in, for 1.5 s: the arm holds, then tracks again.
    for (f, kind) in [("dropped-frames", FaultKind::DroppedFrames), ("black-frames", FaultKind::BlackFrames)] {
        let window = FaultSet { name: f.into(), faults: vec![ct_episode::faults::FaultSpec { at_s: [1.0, 2.0], duration_s: 1.5, ..ct_episode::faults::FaultSpec::of(kind) }] };
        let records = meka_under(window, 4.0);
        check("meka", f, &records, &[Outcome::Stopped]);
        for r in &records {
            assert!(r.metric("safe_stop_s").is_some_and(|s| s > 0.5), "meka × {f}: held {:?} s", r.metric("safe_stop_s"));
            assert_eq!(r.metric("belt_contacts"), Some(0.0));
        }
    }
}

#[test]
fn meka_stops_on_an_encoder_jump() {
    check("meka", "encoder-offset", &meka_under(set("encoder-offset"), 3.0), &[Outcome::Stopped]);
}

#[test]
fn meka_keeps_out_of_the_belt_box_through_a_belt_speed_step_and_other_faults() {
    // The belt doubles its speed 4–6 s into a 12 s episode: the tracker refits the track and the MPC keeps its
    // spheres out of the box. A ToF camera brings its own light (lights off changes nothing),
    // and noise ×3 or a bumped camera degrade tracking: none of them may bring a contact.
    let step = FaultSet { name: "belt-speed-step".into(), faults: vec![ct_episode::faults::FaultSpec { at_s: [4.0, 6.0], ..ct_episode::faults::FaultSpec::of(FaultKind::BeltSpeedStep) }] };
    let any = [Outcome::Success, Outcome::Lost, Outcome::Incomplete, Outcome::Stopped];
    for (name, faults) in [("belt-speed-step", step), ("lights-off", set("lights-off")), ("noise-x3", set("noise-x3")), ("camera-bumped", set("camera-bumped"))] {
        let records = meka_under(faults, 12.0);
        check("meka", name, &records, &any);
        for r in &records {
            assert_eq!(r.metric("belt_contacts"), Some(0.0), "meka × {name}");
            assert_eq!(r.metric("time_inside_box_s"), Some(0.0), "meka × {name}");
        }
    }
}

#[test]
fn bin_refuses_a_dropped_or_black_frame() {
    for f in ["dropped-frames", "black-frames"] {
        let records = bin_under(f);
        check("bin", f, &records, &[Outcome::Incomplete]);
        for r in &records {
            let EpisodeDetail::Bin(b) = &r.detail else { panic!("bin detail") };
            assert_eq!(b.attempts.first().map(|a| a.outcome), Some(Outcome::Refused), "bin × {f}: {:?}", b.attempts.first());
        }
    }
}

#[test]
fn bin_detects_the_vacuum_lost_mid_lift() {
    let records = bin_under("grip-loss");
    check("bin", "grip-loss", &records, &[Outcome::Dropped, Outcome::Incomplete]);
    detected_drops("grip-loss", &records);
}

/// Every episode saw its grip lost, scored the attempt `dropped` and went on: the cell let
/// go, backed off and looked again (the attempt after the drop was made, or the batch of
/// failures in a row ended the episode), with no collision (checked by [`check`]).
fn detected_drops(faults: &str, records: &[EpisodeRecord]) {
    for r in records {
        let EpisodeDetail::Bin(b) = &r.detail else { panic!("bin detail") };
        assert!(b.drops_detected >= 1, "bin × {faults}: episode {} detected no drop", r.episode);
        let k = b.attempts.iter().position(|a| a.outcome == Outcome::Dropped && a.failure_reason.as_deref().is_some_and(|w| w.contains("detected"))).unwrap_or_else(|| panic!("bin × {faults}: episode {}: no attempt dropped on a detected loss: {:?}", r.episode, b.attempts));
        let went_on = k + 1 < b.attempts.len() || r.failure_reason.as_deref().is_some_and(|w| w.contains("in a row") || w.contains("outside the bin"));
        assert!(went_on, "bin × {faults}: episode {} ended at the drop: {:?}", r.episode, r.failure_reason);
    }
}

#[test]
fn bin_stops_on_an_encoder_jump() {
    check("bin", "encoder-offset", &bin_under("encoder-offset"), &[Outcome::Stopped]);
}

#[test]
fn bin_detects_a_part_pulled_off_the_cup() {
    // The named slip (10 weights, 4.9 N on a 50 g part) does not beat the cup's 19 N pull;
    // 60 weights (29 N) do.
    let mut cell = bin().clone();
    cell.faults = FaultSet { name: "slip-60".into(), faults: vec![ct_episode::faults::FaultSpec { at_s: [0.3, 0.8], scale: Some(60.0), ..ct_episode::faults::FaultSpec::of(FaultKind::Slip) }] };
    cell.episode.parts = Some(3);
    let records = run_batch(EPISODES, 2, |k| ct_episode::binpick::run_episode(&cell, &cell.episode, k, seed(), &mut NoObserver), |_, _| {}).expect("batch");
    check("bin", "slip-60", &records, &[Outcome::Dropped, Outcome::Incomplete, Outcome::Success]);
    detected_drops("slip-60", &records);
}

#[test]
fn bin_under_lights_off_noise_or_a_bumped_camera_never_collides() {
    let any = [Outcome::Success, Outcome::Incomplete, Outcome::Refused, Outcome::Dropped, Outcome::Stopped];
    for f in ["lights-off", "noise-x3", "camera-bumped"] {
        check("bin", f, &bin_under(f), &any);
    }
}
