//! The short plain-text table printed on the terminal.

use std::fmt::Write as _;

use ct_types::human;

use super::format::{format_p, format_points, format_value};
use super::{CompareReport, FlipChange, Rate, Verdict};
use crate::direction::Direction;
use crate::options::Correction;
use crate::stats::SprtDecision;

fn rate(r: &Rate) -> String {
    format!("{}/{} {} % [{}–{}]", r.successes, r.episodes, human::fixed(100.0 * r.rate, 1), human::fixed(100.0 * r.interval[0], 0), human::fixed(100.0 * r.interval[1], 0))
}

/// The terminal table of `r`.
pub fn render(r: &CompareReport) -> String {
    let mut s = String::new();
    for (name, side) in [("baseline", &r.baseline), ("candidate", &r.candidate)] {
        let seed = side.batch_seed.map_or(String::new(), |x| format!(", batch seed {x}"));
        let _ = writeln!(s, "{name:<10} {} ({} records{seed}, pipeline {})", side.label, side.records, side.pipelines.join(", "));
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{:<36} {:>5}  {:<22} {:<22} {:<26} {:>9}  verdict", "group / metric", "pairs", "baseline", "candidate", "difference", "p (adj.)");
    for g in &r.groups {
        let su = &g.success;
        let diff = format!("{} [{}, {}]", format_points(su.difference), human::signed(100.0 * su.difference_interval[0], 1), human::signed(100.0 * su.difference_interval[1], 1));
        let p = su.test.adjusted_p.map_or("-".to_string(), format_p);
        let _ = writeln!(s, "{:<36} {:>5}  {:<22} {:<22} {:<26} {:>9}  {}", g.group, g.pairs, rate(&su.baseline), rate(&su.candidate), diff, p, su.test.verdict.name());
        let mut informational = 0;
        for m in &g.metrics {
            if m.direction == Direction::Informational {
                informational += 1;
                continue;
            }
            let f = |v: f64| format_value(&m.name, v);
            // "+" before an increase, none before a difference that prints as zero.
            let sign = if m.mean_difference > 0.0 && f(m.mean_difference).chars().any(|c| matches!(c, '1'..='9')) { "+" } else { "" };
            let diff = format!("{sign}{} [{}, {}]", f(m.mean_difference), f(m.interval[0]), f(m.interval[1]));
            let p = m.test.adjusted_p.map_or("-".to_string(), format_p);
            let name = format!("  {} ({})", m.name, m.direction.label());
            let verdict = match (&m.test.not_gated_because, m.test.verdict) {
                (Some(_), Verdict::Worse | Verdict::Better) => format!("{}, not gated: {} pairs", m.test.verdict.name(), m.pairs),
                (_, v) => v.name().to_string(),
            };
            let _ = writeln!(s, "{name:<36} {:>5}  {:<22} {:<22} {:<26} {p:>9}  {verdict}", m.pairs, f(m.baseline_mean), f(m.candidate_mean), diff);
        }
        if informational > 0 {
            let _ = writeln!(s, "  (+{informational} informational metrics in the report)");
        }
        let lost = g.flips.iter().filter(|f| f.change == FlipChange::Lost).count();
        let _ = writeln!(s, "  flipped seeds: {lost} success -> failure, {} failure -> success", g.flips.len() - lost);
        if let Some(sp) = &g.sprt {
            let what = match (sp.decision, sp.stopped_at_pair) {
                (SprtDecision::CandidateWorse, Some(k)) => format!("candidate worse, would stop at pair {k}"),
                (SprtDecision::NoRegression, Some(k)) => format!("no regression, would stop at pair {k}"),
                _ => format!("undecided after {} pairs ({} discordant)", g.pairs, sp.discordant_seen),
            };
            let _ = writeln!(s, "  SPRT: {what}");
        }
    }
    for u in &r.unpaired_groups {
        let _ = writeln!(s, "{:<36} {:>5}  (only one side ran it: {} baseline, {} candidate seeds)", u.group, 0, u.baseline_seeds, u.candidate_seeds);
    }
    let gate = &r.gate;
    let correction = match gate.correction {
        Correction::Holm => "Holm",
        Correction::None => "uncorrected",
    };
    let _ = writeln!(s);
    if gate.regressed {
        let what: Vec<String> = gate.regressions.iter().map(|x| format!("{} {}", x.group, x.what)).collect();
        let _ = writeln!(s, "result: REGRESSED ({} of {} gated tests, {correction}, alpha {}): {}", gate.regressions.len(), gate.tests, gate.alpha, what.join("; "));
    } else {
        let _ = writeln!(s, "result: no significant regression ({} gated tests, {correction}, alpha {})", gate.tests, gate.alpha);
    }
    debug_assert!(r.groups.iter().all(|g| g.metrics.iter().all(|m| m.test.verdict != Verdict::Regressed || m.test.gated)));
    s
}
