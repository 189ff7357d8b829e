//! The KR16 paper's recognition experiment, small: one day, one location, one slope and one
//! scale (48 test views after training on 24). It checks what was measured on this twin, not
//! the paper's figures: the full vector is far above chance and at least as good as its
//! worst cue, contour and depth together beat each alone, the training set-up itself is
//! recognised mostly right, and the report is a function of the seed whatever the threads.
//!
//! Measured at seed 16 (percent; chance is 12.5), segmenting with the pixels that rise
//! above the table, binning heights above the local plane and voting over five orderings:
//! control BOF+SFS+Depth 87.5, BOF+Depth 87.5, factored BOF/Depth 100; base BOF 70.8, SFS
//! 16.7, Depth 45.8, BOF+Depth 91.7, BOF+SFS+Depth 79.2, BOF/Depth 100. The first version
//! (grey level alone, depths
//! below the top) had base BOF+Depth 70.8 and BOF+SFS+Depth 50.0, under the base-set floor
//! of 75 % for contour and depth below; the grey level alone with heights above the local
//! plane has 83.3 and 62.5.

use std::sync::OnceLock;

use celltwin_scenarios::world;
use ct_episode::kr16::experiment::{ExperimentConfig, ExperimentReport, run_experiment};

fn config() -> ExperimentConfig {
    ExperimentConfig { days: 1, locations: 1, slopes_deg: vec![25.0], closer: vec![0.4], robustness_lightings: 1, ..ExperimentConfig::paper(16) }
}

/// The small experiment, run once for every test of this module (two threads).
fn report() -> &'static ExperimentReport {
    static REPORT: OnceLock<ExperimentReport> = OnceLock::new();
    REPORT.get_or_init(|| run_experiment(&world("kr16_stereo.toml"), &config(), 2, |_, _| {}).unwrap_or_else(|e| panic!("{e}")))
}

fn rate(report: &ExperimentReport, condition: &str, features: &str) -> f64 {
    let c = report.condition(condition).unwrap_or_else(|| panic!("no condition {condition}"));
    c.features.iter().find(|f| f.features == features).unwrap_or_else(|| panic!("no feature set {features}")).overall.percent
}

#[test]
fn the_small_experiment_tests_every_condition_it_was_asked_for() {
    let r = report();
    let views: Vec<(&str, usize)> = r.conditions.iter().map(|c| (c.label.as_str(), c.views)).collect();
    assert_eq!(views, vec![("control", 8), ("base", 24), ("slope 25°", 8), ("scale 40 %", 8)]);
    assert_eq!(r.views.len(), 48);
    assert_eq!(r.training.samples, 24, "{:?}", r.training);
    assert_eq!(r.fig14.len(), 6);
    assert_eq!(r.feature_sets.len(), 7, "the six of Fig. 14 and the factored classifier");
    assert!(r.factored_by_slope.contains_key(&25) && r.factored_by_scale.contains_key(&40));
    assert!(r.full_vector_by_slope.contains_key(&25) && r.full_vector_by_scale.contains_key(&40));
    // Every view is of one part, and segmentation finds it.
    let lost: Vec<_> = r.views.iter().filter(|v| v.failure.is_some()).collect();
    assert!(lost.len() <= 2, "views without a descriptor: {lost:?}");
}

#[test]
fn the_full_vector_is_far_above_chance_and_no_worse_than_its_worst_cue() {
    let r = report();
    let table = r.tables();
    let full = rate(r, "base", "BOF+SFS+Depth");
    // Chance is 12.5 % (eight workpieces).
    assert!(full >= 3.0 * 12.5, "full vector {full} %\n{table}");
    let worst = ["BOF", "SFS", "Depth"].iter().map(|f| rate(r, "base", f)).fold(f64::INFINITY, f64::min);
    assert!(full >= worst, "full {full} % < worst cue {worst} %\n{table}");
    // Contour and depth together beat each alone (the look-alike pairs share a contour).
    let both = rate(r, "base", "BOF+Depth");
    assert!(both > rate(r, "base", "BOF") && both > rate(r, "base", "Depth"), "{table}");
    // Across the nine lightings, contour and depth recognise three parts in four.
    assert!(both >= 75.0, "BOF+Depth {both} %\n{table}");
    // The factored classifier (section by BOF, top by depth) does at least as well as the
    // concatenation and gets nine parts in ten across the lightings.
    let factored = rate(r, "base", "BOF/Depth");
    assert!(factored >= 90.0 && factored >= both, "BOF/Depth {factored} %\n{table}");
    // Under the lighting it was trained in, most parts are recognised.
    assert!(rate(r, "control", "BOF+SFS+Depth") >= 75.0, "{table}");
}

#[test]
fn the_report_is_a_function_of_the_seed_whatever_the_threads() {
    let one = run_experiment(&world("kr16_stereo.toml"), &config(), 1, |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(&one, report());
}
