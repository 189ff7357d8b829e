use super::*;
use crate::report::FlipChange;
use crate::stats::SprtDecision;
use crate::testing::{BATCH_SEED, batch, episodes, record};

fn weakened(n: usize, lost: &[usize], extra_error_m: f64) -> Vec<EpisodeRecord> {
    let mut records = episodes(n, &[]);
    for r in &mut records {
        if lost.contains(&r.episode) {
            r.finish(ct_episode::Outcome::WrongPart, Some("picked pyramidal_square instead of rounded_square".into()));
        }
        let e = r.metric("grasp_position_error_m").unwrap_or(0.0);
        r.set_metric("grasp_position_error_m", e + extra_error_m);
    }
    records
}

#[test]
fn a_batch_compared_with_itself_regresses_nowhere() {
    let b = batch("base/episodes.jsonl", episodes(20, &[3, 11]));
    let report = compare(&b, &b.clone(), &CompareOptions::default()).expect("compares");
    assert!(!report.regressed());
    assert_eq!(report.gate.tests, 0, "nothing differs: nothing can reject");
    let g = &report.groups[0];
    assert_eq!((g.pairs, g.success.mcnemar_p, g.flips.len()), (20, 1.0, 0));
    assert_eq!(g.success.test.verdict, Verdict::Unchanged);
    for m in &g.metrics {
        assert!(matches!(m.test.verdict, Verdict::Unchanged | Verdict::Informational), "{} {:?}", m.name, m.test.verdict);
        assert_eq!(m.mean_difference, 0.0);
    }
    assert!(report.table().contains("no significant regression"), "{}", report.table());
    assert!(report.markdown().contains("No significant regression"));
}

#[test]
fn a_weakened_batch_is_named_as_regressed() {
    let b = batch("base/episodes.jsonl", episodes(30, &[]));
    let c = batch("weak/episodes.jsonl", weakened(30, &[1, 4, 7, 10, 13, 16, 19, 22], 0.002));
    let report = compare(&b, &c, &CompareOptions::default()).expect("compares");
    assert!(report.regressed());
    let what: Vec<&str> = report.gate.regressions.iter().map(|r| r.what.as_str()).collect();
    assert_eq!(what, vec!["success rate", "grasp_position_error_m"]);
    let g = &report.groups[0];
    assert_eq!((g.success.table.baseline_only, g.success.table.candidate_only), (8, 0));
    assert!((g.success.mcnemar_p - 2.0 / 256.0).abs() < 1e-12);
    let m = g.metrics.iter().find(|m| m.name == "grasp_position_error_m").expect("measured");
    assert!((m.mean_difference - 0.002).abs() < 1e-12 && m.interval[0] > 0.0);
    // The signed component is informational, whatever it does.
    assert!(g.metrics.iter().any(|m| m.name == "grasp_error_x_m" && m.test.verdict == Verdict::Informational));
    // Flips with both outcomes and a true replay line.
    assert_eq!(g.flips.len(), 8);
    let f = &g.flips[0];
    assert_eq!((f.change, f.baseline.episode, f.candidate.outcome), (FlipChange::Lost, 1, ct_episode::Outcome::WrongPart));
    assert_eq!(f.candidate.replay.as_deref(), Some(format!("celltwin run worlds/kr16_stereo.toml --seed {BATCH_SEED} --episodes 2 --out out/replay-{BATCH_SEED}-1").as_str()));
    let md = report.markdown();
    assert!(md.contains("**REGRESSED**") && md.contains("picked pyramidal_square instead of rounded_square"), "{md}");
    assert!(report.table().contains("result: REGRESSED"), "{}", report.table());
}

#[test]
fn a_margin_tolerates_a_small_loss_but_not_a_large_one() {
    let b = batch("b", episodes(40, &[]));
    let c = batch("c", weakened(40, &[0, 5, 10, 15, 20, 25, 30, 35], 0.0));
    let strict = compare(&b, &c, &CompareOptions::default()).expect("compares");
    assert!(strict.regressed(), "8 of 40 lost, McNemar p = 0.008");
    let tolerant = CompareOptions { success_margin: Some(0.25), ..Default::default() };
    let r = compare(&b, &c, &tolerant).expect("compares");
    assert!(!r.regressed(), "a 20-point loss is within a 25-point margin");
    assert_eq!(r.groups[0].success.non_inferiority_shown, Some(false));
    let narrow = CompareOptions { success_margin: Some(0.02), ..Default::default() };
    assert!(compare(&b, &c, &narrow).expect("compares").regressed());
}

#[test]
fn metric_margins_and_directions_decide_metric_regressions() {
    let b = batch("b", episodes(20, &[]));
    let c = batch("c", weakened(20, &[], 0.002));
    assert!(compare(&b, &c, &CompareOptions::default()).expect("compares").regressed());
    let mut opts = CompareOptions::default();
    opts.metric_margins.insert("grasp_position_error_m".into(), 0.005);
    let r = compare(&b, &c, &opts).expect("compares");
    assert!(!r.regressed(), "2 mm worse is within a 5 mm margin");
    // A better candidate never regresses.
    let better = batch("c", weakened(20, &[], -0.001));
    let r = compare(&b, &better, &CompareOptions::default()).expect("compares");
    assert!(!r.regressed());
    assert!(r.groups[0].metrics.iter().any(|m| m.name == "grasp_position_error_m" && m.test.verdict == Verdict::Improved));
}

#[test]
fn the_report_is_the_same_bytes_every_time() {
    let b = batch("b", episodes(25, &[2]));
    let c = batch("c", weakened(25, &[5, 9], 0.0004));
    let opts = CompareOptions { sprt: Some(Default::default()), ..Default::default() };
    let (r1, r2) = (compare(&b, &c, &opts).expect("compares"), compare(&b, &c, &opts).expect("compares"));
    assert_eq!(r1.to_json(), r2.to_json());
    assert_eq!(r1.markdown(), r2.markdown());
    assert_eq!(crate::render_png(&r1).expect("plots"), crate::render_png(&r2).expect("plots"));
    assert!(!r1.to_json().contains("wall"), "no wall time in the JSON");
    // The records came in another order: same report.
    let mut shuffled = c.clone();
    shuffled.records.reverse();
    assert_eq!(compare(&b, &shuffled, &opts).expect("compares").to_json(), r1.to_json());
}

#[test]
fn sprt_reports_where_it_would_stop() {
    let b = batch("b", episodes(40, &[]));
    let c = batch("c", weakened(40, &(0..40).filter(|k| k % 3 == 0).collect::<Vec<_>>(), 0.0));
    let opts = CompareOptions { sprt: Some(Default::default()), ..Default::default() };
    let r = compare(&b, &c, &opts).expect("compares");
    let s = r.groups[0].sprt.expect("asked for");
    // Losses at episodes 0, 3, 6...: the eighth (episode 21) crosses ln(0.9/0.05).
    assert_eq!((s.decision, s.stopped_at_pair, s.discordant_seen), (SprtDecision::CandidateWorse, Some(22), 8));
    assert!(r.markdown().contains("would stop at pair 22 of 40 deciding candidate worse"));
}

#[test]
fn unpaired_seeds_are_counted_and_left_out() {
    let b = batch("b", episodes(12, &[]));
    let c = batch("c", episodes(10, &[]));
    let r = compare(&b, &c, &CompareOptions::default()).expect("compares");
    assert_eq!((r.groups[0].pairs, r.groups[0].baseline_only_seeds), (10, 2));
    assert!(r.notes.iter().any(|n| n.starts_with("2 seeds were run by one side only")));
}

#[test]
fn an_unknown_or_wrong_batch_seed_gives_no_replay_line() {
    let b = Batch::new("b", episodes(10, &[]));
    let c = Batch::new("c", weakened(10, &[2], 0.0)).with_batch_seed(BATCH_SEED + 1);
    let r = compare(&b, &c, &CompareOptions::default()).expect("compares");
    let f = &r.groups[0].flips[0];
    assert_eq!((f.baseline.replay.as_ref(), f.candidate.replay.as_ref()), (None, None));
    assert!(r.notes.iter().any(|n| n.contains("does not derive the records' seeds")));
    assert_eq!(r.candidate.batch_seed, None);
}

#[test]
fn malformed_lines_are_named_by_file_and_line() {
    let line = serde_json::to_string(&record(0, true)).expect("serialises");
    let text = format!("{line}\n\n{{\"episode\": 1}}\n");
    let e = Batch::from_jsonl("x/episodes.jsonl", &text).expect_err("line 3 is not a record");
    assert!(e.to_string().starts_with("x/episodes.jsonl:3: not an episode record"), "{e}");
    assert!(matches!(Batch::from_jsonl("y.jsonl", "\n"), Err(CompareError::Empty { .. })));
    assert_eq!(Batch::from_jsonl("z", &line).expect("parses").records, vec![record(0, true)]);
}

#[test]
fn bad_options_are_refused() {
    let b = batch("b", episodes(5, &[]));
    for opts in [
        CompareOptions { confidence: 1.0, ..Default::default() },
        CompareOptions { alpha: 0.0, ..Default::default() },
        CompareOptions { success_margin: Some(-0.1), ..Default::default() },
        CompareOptions { sprt: Some(crate::SprtOptions { p1: 0.7, ..Default::default() }), ..Default::default() },
    ] {
        assert!(matches!(compare(&b, &b, &opts), Err(CompareError::Options(_))), "{opts:?}");
    }
}

#[test]
fn metrics_on_too_few_pairs_are_reported_not_gated() {
    let b = batch("b", episodes(4, &[]));
    let worse = batch("c", weakened(4, &[], 0.01));
    let r = compare(&b, &worse, &CompareOptions::default()).expect("compares");
    let m = r.groups[0].metrics.iter().find(|m| m.name == "grasp_position_error_m").expect("measured");
    assert!(!m.test.gated && m.test.verdict == Verdict::Worse && !r.regressed(), "{m:?}");
    assert_eq!(r.gate.too_few_pairs, 1);
    assert!(r.table().contains("not gated: 4 pairs"), "{}", r.table());
    let better = batch("c", weakened(4, &[], -0.001));
    let r = compare(&b, &better, &CompareOptions::default()).expect("compares");
    assert!(r.groups[0].metrics.iter().any(|m| m.name == "grasp_position_error_m" && m.test.verdict == Verdict::Better), "no 'improved' on 4 pairs");
}
