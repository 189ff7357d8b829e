//! The comparison itself: pair, compute each group's statistics, then run the gate over the
//! whole family of tests.

use std::collections::BTreeSet;

use ct_episode::EpisodeRecord;
use ct_types::stream_rng;

use crate::batch::Batch;
use crate::direction::{Direction, direction};
use crate::error::CompareError;
use crate::options::{CompareOptions, Correction};
use crate::pairing::{Pair, PairedGroup, pair};
use crate::report::{CompareReport, Flip, FlipChange, FlipSide, Gate, GroupReport, MetricComparison, Rate, Regression, Side, SuccessComparison, Test, UnpairedGroup, Verdict, FORMAT};
use crate::stats::{self, PairedTable};

/// The name under which the records' collision count is compared as a metric.
pub const COLLISIONS: &str = "collisions";

/// Compares `candidate` with `baseline` seed by seed (see the crate documentation for what is
/// computed and how the gate decides).
pub fn compare(baseline: &Batch, candidate: &Batch, options: &CompareOptions) -> Result<CompareReport, CompareError> {
    options.check()?;
    let groups = pair(baseline, candidate)?;
    let (seed_b, seed_c) = (baseline.verified_batch_seed(), candidate.verified_batch_seed());
    let mut reports = Vec::new();
    let mut unpaired_groups = Vec::new();
    for g in &groups {
        if g.pairs.is_empty() {
            unpaired_groups.push(UnpairedGroup { key: g.key.clone(), group: g.key.to_string(), baseline_seeds: g.baseline_only.len(), candidate_seeds: g.candidate_only.len() });
        } else {
            reports.push(group_report(g, options, seed_b, seed_c));
        }
    }
    let gate = run_gate(&mut reports, options);
    let notes = notes(baseline, candidate, seed_b, seed_c, &reports, &unpaired_groups);
    Ok(CompareReport { format: FORMAT, baseline: side(baseline, seed_b), candidate: side(candidate, seed_c), options: options.clone(), groups: reports, unpaired_groups, gate, notes })
}

fn side(b: &Batch, verified_seed: Option<u64>) -> Side {
    let pipelines: BTreeSet<&str> = b.records.iter().map(|r| r.pipeline.as_str()).collect();
    Side { label: b.label.clone(), batch_seed: verified_seed, records: b.records.len(), pipelines: pipelines.into_iter().map(str::to_string).collect() }
}

fn group_report(g: &PairedGroup<'_>, options: &CompareOptions, seed_b: Option<u64>, seed_c: Option<u64>) -> GroupReport {
    let success = success_comparison(&g.pairs, options);
    let names = metric_names(&g.pairs);
    let metrics = names.iter().map(|name| metric_comparison(g, name, options)).collect();
    let flips = g
        .pairs
        .iter()
        .filter(|p| p.baseline.success != p.candidate.success)
        .map(|p| Flip {
            seed: p.seed(),
            change: if p.baseline.success { FlipChange::Lost } else { FlipChange::Gained },
            baseline: flip_side(p.baseline, seed_b),
            candidate: flip_side(p.candidate, seed_c),
        })
        .collect();
    let sprt = options.sprt.map(|o| stats::sprt(g.pairs.iter().map(|p| (p.baseline.success != p.candidate.success).then_some(p.candidate.success)), &o));
    GroupReport { key: g.key.clone(), group: g.key.to_string(), pairs: g.pairs.len(), baseline_only_seeds: g.baseline_only.len(), candidate_only_seeds: g.candidate_only.len(), success, metrics, flips, sprt }
}

fn rate(successes: usize, n: usize, z: f64) -> Rate {
    let (lo, hi) = stats::wilson(successes, n, z);
    Rate { successes, episodes: n, rate: successes as f64 / n as f64, interval: [lo, hi] }
}

fn success_comparison(pairs: &[Pair<'_>], options: &CompareOptions) -> SuccessComparison {
    let mut t = PairedTable::default();
    for p in pairs {
        match (p.baseline.success, p.candidate.success) {
            (true, true) => t.both += 1,
            (true, false) => t.baseline_only += 1,
            (false, true) => t.candidate_only += 1,
            (false, false) => t.neither += 1,
        }
    }
    let n = t.pairs();
    let z = stats::two_sided_z(options.confidence);
    let (lo, hi) = stats::newcombe_paired_difference(&t, options.confidence);
    let mcnemar_p = stats::mcnemar_exact(t.baseline_only as u64, t.candidate_only as u64);
    let difference = t.difference();
    let discordant = t.baseline_only + t.candidate_only;
    let p = match options.success_margin {
        None if t.baseline_only > t.candidate_only => mcnemar_p,
        None => 1.0,
        Some(m) => stats::newcombe_p_upper_below(&t, -m),
    };
    let verdict = if discordant == 0 || difference == 0.0 {
        Verdict::Unchanged
    } else if difference < 0.0 {
        Verdict::Worse
    } else if mcnemar_p < options.alpha {
        Verdict::Improved
    } else {
        Verdict::Better
    };
    let test = if discordant == 0 {
        Test { gated: false, not_gated_because: Some("no seed flipped".into()), p: 1.0, adjusted_p: None, verdict }
    } else {
        Test { gated: true, not_gated_because: None, p, adjusted_p: None, verdict }
    };
    SuccessComparison {
        baseline: rate(t.baseline_successes(), n, z),
        candidate: rate(t.candidate_successes(), n, z),
        table: t,
        difference,
        difference_interval: [lo, hi],
        mcnemar_p,
        margin: options.success_margin,
        non_inferiority_shown: options.success_margin.map(|m| lo > -m),
        test,
    }
}

/// The value compared under `name`: the collision count, or a named metric.
fn value(r: &EpisodeRecord, name: &str) -> Option<f64> {
    if name == COLLISIONS { Some(r.collisions as f64) } else { r.metric(name) }
}

/// `collisions` and every metric both sides of at least one pair measured.
fn metric_names(pairs: &[Pair<'_>]) -> BTreeSet<String> {
    let mut names = BTreeSet::from([COLLISIONS.to_string()]);
    for p in pairs {
        for name in p.baseline.metrics.keys() {
            if p.candidate.metrics.contains_key(name) {
                names.insert(name.clone());
            }
        }
    }
    names
}

fn metric_comparison(g: &PairedGroup<'_>, name: &str, options: &CompareOptions) -> MetricComparison {
    let values: Vec<(f64, f64)> = g.pairs.iter().filter_map(|p| Some((value(p.baseline, name)?, value(p.candidate, name)?))).collect();
    let n = values.len();
    let diffs: Vec<f64> = values.iter().map(|(b, c)| c - b).collect();
    let mean = |xs: &mut dyn Iterator<Item = f64>| xs.sum::<f64>() / n as f64;
    let baseline_mean = mean(&mut values.iter().map(|v| v.0));
    let candidate_mean = mean(&mut values.iter().map(|v| v.1));
    let stream = format!("compare/bootstrap/{}/{}/{}/{name}", g.key.cell, g.key.world, g.key.condition_set);
    let boot = stats::paired_bootstrap(&diffs, options.bootstrap_resamples, &mut stream_rng(options.bootstrap_seed, &stream));
    let mean_difference = boot.as_ref().map_or(0.0, |b| b.mean_difference);
    let interval = boot.as_ref().map_or([0.0, 0.0], |b| {
        let (lo, hi) = b.interval(options.confidence);
        [lo, hi]
    });
    let candidate_higher = diffs.iter().filter(|&&d| d > 0.0).count();
    let candidate_lower = diffs.iter().filter(|&&d| d < 0.0).count();
    let sign_test_p = stats::sign_test(candidate_lower as u64, candidate_higher as u64);
    let dir = direction(name);
    let margin = options.metric_margins.get(name).copied().unwrap_or(0.0);
    let (p_worse, p_better) = match (&boot, dir) {
        (Some(b), Direction::LowerIsBetter) => (b.p_above(margin), b.p_below(0.0)),
        (Some(b), Direction::HigherIsBetter) => (b.p_below(-margin), b.p_above(0.0)),
        _ => (1.0, 1.0),
    };
    let any_difference = candidate_higher + candidate_lower > 0;
    let worse_mean = dir.worse_sign() * mean_difference;
    let verdict = if dir == Direction::Informational {
        Verdict::Informational
    } else if !any_difference || worse_mean == 0.0 {
        Verdict::Unchanged
    } else if worse_mean > 0.0 {
        Verdict::Worse
    } else if p_better < options.alpha && n >= options.min_metric_pairs {
        Verdict::Improved
    } else {
        Verdict::Better
    };
    let not_gated_because = if dir == Direction::Informational {
        Some("informational metric".to_string())
    } else if !any_difference {
        Some("no pair differs".to_string())
    } else if n < options.min_metric_pairs {
        Some(format!("measured on {n} pairs, fewer than {}", options.min_metric_pairs))
    } else {
        None
    };
    let test = Test { gated: not_gated_because.is_none(), not_gated_because, p: p_worse, adjusted_p: None, verdict };
    MetricComparison { name: name.to_string(), direction: dir, pairs: n, baseline_mean, candidate_mean, mean_difference, interval, candidate_higher, candidate_lower, sign_test_p, margin, test }
}

fn flip_side(r: &EpisodeRecord, batch_seed: Option<u64>) -> FlipSide {
    FlipSide {
        episode: r.episode,
        outcome: r.outcome,
        failure_reason: r.failure_reason.clone(),
        pipeline: r.pipeline.clone(),
        replay: batch_seed.map(|s| replay_command(&r.world, s, r.episode)),
    }
}

/// The command line that reruns episode `episode` of the batch seeded `batch_seed`: a batch
/// of `episode + 1` episodes, whose last row (and recording) is that episode. There is no
/// flag to run a single episode; episodes are seeded by index, so the shorter batch repeats
/// it exactly.
pub fn replay_command(world: &str, batch_seed: u64, episode: usize) -> String {
    format!("celltwin run worlds/{world}.toml --seed {batch_seed} --episodes {} --out out/replay-{batch_seed}-{episode}", episode + 1)
}

/// Runs the gate over every gated test of every group: Holm (or no correction) at
/// `options.alpha`, then the verdicts of the tests that reject become `Regressed`.
fn run_gate(groups: &mut [GroupReport], options: &CompareOptions) -> Gate {
    let mut tests: Vec<&mut Test> = Vec::new();
    let (mut without_difference, mut too_few_pairs) = (0, 0);
    for g in groups.iter_mut() {
        if g.success.test.gated {
            tests.push(&mut g.success.test);
        } else {
            without_difference += 1;
        }
        for m in &mut g.metrics {
            if m.test.gated {
                tests.push(&mut m.test);
            } else if m.direction != Direction::Informational {
                if m.candidate_higher + m.candidate_lower == 0 {
                    without_difference += 1;
                } else {
                    too_few_pairs += 1;
                }
            }
        }
    }
    let raw: Vec<f64> = tests.iter().map(|t| t.p).collect();
    let adjusted = match options.correction {
        Correction::Holm => stats::holm_adjusted(&raw),
        Correction::None => raw,
    };
    for (t, adj) in tests.iter_mut().zip(&adjusted) {
        t.adjusted_p = Some(*adj);
        if *adj < options.alpha {
            t.verdict = Verdict::Regressed;
        }
    }
    let family = tests.len();
    let mut regressions = Vec::new();
    for g in groups.iter() {
        let s = &g.success;
        if s.test.verdict == Verdict::Regressed {
            let margin = s.margin.map_or(String::new(), |m| format!(", beyond the margin of {:.1} points", 100.0 * m));
            regressions.push(Regression {
                group: g.group.clone(),
                what: "success rate".into(),
                detail: format!(
                    "{}/{} -> {}/{} on the same seeds ({} lost, {} gained; McNemar p = {}{}; adjusted p = {})",
                    s.baseline.successes,
                    s.baseline.episodes,
                    s.candidate.successes,
                    s.candidate.episodes,
                    s.table.baseline_only,
                    s.table.candidate_only,
                    crate::report::format_p(s.mcnemar_p),
                    margin,
                    crate::report::format_p(s.test.adjusted_p.unwrap_or(1.0))
                ),
            });
        }
        for m in &g.metrics {
            if m.test.verdict == Verdict::Regressed {
                regressions.push(Regression {
                    group: g.group.clone(),
                    what: m.name.clone(),
                    detail: format!(
                        "mean {} -> {} ({} better), paired difference {} [{}, {}] over {} pairs; adjusted p = {}",
                        crate::report::format_value(&m.name, m.baseline_mean),
                        crate::report::format_value(&m.name, m.candidate_mean),
                        m.direction.label(),
                        crate::report::format_value(&m.name, m.mean_difference),
                        crate::report::format_value(&m.name, m.interval[0]),
                        crate::report::format_value(&m.name, m.interval[1]),
                        m.pairs,
                        crate::report::format_p(m.test.adjusted_p.unwrap_or(1.0))
                    ),
                });
            }
        }
    }
    Gate { correction: options.correction, alpha: options.alpha, tests: family, without_difference, too_few_pairs, regressed: !regressions.is_empty(), regressions }
}

fn notes(baseline: &Batch, candidate: &Batch, seed_b: Option<u64>, seed_c: Option<u64>, groups: &[GroupReport], unpaired: &[UnpairedGroup]) -> Vec<String> {
    let mut notes = Vec::new();
    let unpaired_seeds: usize = groups.iter().map(|g| g.baseline_only_seeds + g.candidate_only_seeds).sum::<usize>() + unpaired.iter().map(|u| u.baseline_seeds + u.candidate_seeds).sum::<usize>();
    if unpaired_seeds > 0 {
        notes.push(format!("{unpaired_seeds} seeds were run by one side only and are not compared."));
    }
    for (b, seed) in [(baseline, seed_b), (candidate, seed_c)] {
        match (b.batch_seed, seed) {
            (None, _) => notes.push(format!("{}: batch seed unknown (no summary.json): no replay command lines for its episodes.", b.label)),
            (Some(s), None) => notes.push(format!("{}: batch seed {s} does not derive the records' seeds (a merged or edited batch?): no replay command lines for its episodes.", b.label)),
            _ => {}
        }
    }
    if groups.iter().any(|g| !g.flips.is_empty()) && (seed_b.is_some() || seed_c.is_some()) {
        notes.push(
            "Replay: `celltwin run` has no flag to run one episode; episodes are seeded by index, so a batch of k + 1 episodes with the batch seed reruns episode k as its last row and recording. Run it with that side's build, its world file (assumed at worlds/<world>.toml) and the batch's other run options (--parts, --target, --heap-parts, --controller, --duration), which the records do not hold."
                .into(),
        );
    }
    if groups.iter().any(|g| g.metrics.iter().any(|m| m.name != COLLISIONS && m.pairs < g.pairs)) {
        notes.push("Metrics measured on some episodes only (e.g. grasp error on picks that reached the part) are compared over the pairs where both sides measured them: a candidate that fails more may look better on them.".into());
    }
    notes.push("Wall-clock time is not compared (it is not a function of the seed).".into());
    notes
}

#[cfg(test)]
mod tests;
