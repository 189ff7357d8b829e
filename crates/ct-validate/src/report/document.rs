//! The report's content as a small document model, built once and written out as Markdown
//! or HTML by their renderers (so the two never say different things).

use super::format::{format_confidence, format_p, format_points, format_rate, format_rate_interval, format_value};
use super::{CompareReport, FlipChange, FlipSide, GroupReport, Verdict};
use crate::direction::{HIGHER_IS_BETTER, LOWER_IS_BETTER, SIGNED};
use crate::options::Correction;
use crate::stats::SprtDecision;

/// A piece of text with its emphasis.
#[derive(Clone, Debug, PartialEq)]
pub enum Span {
    /// Plain text.
    Text(String),
    /// Emphasised.
    Strong(String),
    /// Code or a name.
    Code(String),
    /// A bad verdict.
    Bad(String),
    /// A good verdict.
    Good(String),
}

/// A block of the document.
#[derive(Clone, Debug, PartialEq)]
pub enum Block {
    /// A heading of level 1–3.
    Heading(u8, String),
    /// A paragraph.
    Para(Vec<Span>),
    /// A table: header and rows of cells.
    Table(Vec<String>, Vec<Vec<Vec<Span>>>),
    /// A bulleted list.
    List(Vec<Vec<Span>>),
    /// Lines of code.
    Code(Vec<String>),
    /// The plot.
    Plot,
}

fn text(s: impl Into<String>) -> Span {
    Span::Text(s.into())
}

fn cell(s: impl Into<String>) -> Vec<Span> {
    vec![text(s)]
}

fn verdict_cell(v: Verdict) -> Vec<Span> {
    match v {
        Verdict::Regressed => vec![Span::Bad(v.name().into())],
        Verdict::Improved => vec![Span::Good(v.name().into())],
        _ => cell(v.name()),
    }
}

/// The whole report.
pub fn build(r: &CompareReport) -> Vec<Block> {
    let mut d = vec![Block::Heading(1, "celltwin compare".into())];
    d.push(Block::Para(verdict_line(r)));
    let sides = [("baseline", &r.baseline), ("candidate", &r.candidate)];
    d.push(Block::Table(
        ["", "batch", "records", "batch seed", "pipelines"].map(String::from).to_vec(),
        sides.iter().map(|(name, s)| vec![cell(*name), vec![Span::Code(s.label.clone())], cell(s.records.to_string()), cell(s.batch_seed.map_or("unknown".into(), |x| x.to_string())), cell(s.pipelines.join(", "))]).collect(),
    ));
    d.push(Block::Plot);
    d.push(Block::Para(vec![text(format!(
        "The plot shows each group's success rate over its paired seeds, baseline (blue) and candidate (orange), with {} Wilson intervals.",
        format_confidence(r.options.confidence)
    ))]));
    for g in &r.groups {
        group(&mut d, r, g);
    }
    if !r.unpaired_groups.is_empty() {
        d.push(Block::Heading(2, "Groups run by one side only".into()));
        d.push(Block::Table(
            ["group", "baseline seeds", "candidate seeds"].map(String::from).to_vec(),
            r.unpaired_groups.iter().map(|u| vec![vec![Span::Code(u.group.clone())], cell(u.baseline_seeds.to_string()), cell(u.candidate_seeds.to_string())]).collect(),
        ));
    }
    d.push(Block::Heading(2, "Notes".into()));
    d.push(Block::List(r.notes.iter().map(|n| vec![text(n.clone())]).collect()));
    method(&mut d, r);
    d
}

fn verdict_line(r: &CompareReport) -> Vec<Span> {
    let g = &r.gate;
    let correction = match g.correction {
        Correction::Holm => "Holm-corrected",
        Correction::None => "uncorrected",
    };
    let family = format!("{} gated tests, {correction}, family-wise α = {}", g.tests, g.alpha);
    let left_out = format!(
        " Not gated: {} directional tests where no pair differs{}; informational metrics never are.",
        g.without_difference,
        if g.too_few_pairs > 0 { format!(", {} metrics measured on too few pairs", g.too_few_pairs) } else { String::new() }
    );
    if g.regressed {
        let what: Vec<String> = g.regressions.iter().map(|x| format!("{} {}", x.group, x.what)).collect();
        vec![Span::Bad("REGRESSED".into()), text(format!(": {} of {family}: {}.{left_out}", g.regressions.len(), what.join("; ")))]
    } else {
        vec![Span::Good("No significant regression".into()), text(format!(" ({family}).{left_out}"))]
    }
}

fn group(d: &mut Vec<Block>, r: &CompareReport, g: &GroupReport) {
    let conf = format_confidence(r.options.confidence);
    let s = &g.success;
    d.push(Block::Heading(2, g.group.clone()));
    let mut pairs = format!("{} paired seeds.", g.pairs);
    if g.baseline_only_seeds + g.candidate_only_seeds > 0 {
        pairs.push_str(&format!(" Not compared: {} seeds only in the baseline, {} only in the candidate.", g.baseline_only_seeds, g.candidate_only_seeds));
    }
    d.push(Block::Para(vec![text(pairs)]));
    for reg in r.gate.regressions.iter().filter(|x| x.group == g.group) {
        d.push(Block::Para(vec![Span::Bad(format!("Regression: {}", reg.what)), text(format!(": {}.", reg.detail))]));
    }
    d.push(Block::Heading(3, "Success rate".into()));
    d.push(Block::Table(
        vec![String::new(), "successes".into(), "rate".into(), format!("{conf} Wilson interval")],
        [("baseline", &s.baseline), ("candidate", &s.candidate)]
            .iter()
            .map(|(name, x)| vec![cell(*name), cell(format!("{}/{}", x.successes, x.episodes)), cell(format_rate(x.rate)), cell(format_rate_interval(x.interval))])
            .collect(),
    ));
    let t = &s.table;
    d.push(Block::Para(vec![text(format!(
        "Seed by seed: both succeeded {}, lost {} (baseline only), gained {} (candidate only), both failed {}. Difference (candidate − baseline) {}, {conf} Newcombe paired interval [{}, {}]; exact McNemar p = {} on {} discordant seeds.",
        t.both,
        t.baseline_only,
        t.candidate_only,
        t.neither,
        format_points(s.difference),
        format_points(s.difference_interval[0]),
        format_points(s.difference_interval[1]),
        format_p(s.mcnemar_p),
        t.baseline_only + t.candidate_only
    ))]));
    if let (Some(m), Some(shown)) = (s.margin, s.non_inferiority_shown) {
        d.push(Block::Para(vec![text(format!(
            "Non-inferiority margin {:.1} pts: the gate fails only if the interval's upper bound is below {}; non-inferiority itself (lower bound above {}) is {}.",
            100.0 * m,
            format_points(-m),
            format_points(-m),
            if shown { "shown" } else { "not shown" }
        ))]));
    }
    let mut gate = vec![text("Gate: ")];
    match (&s.test.not_gated_because, s.test.adjusted_p) {
        (Some(why), _) => gate.push(text(format!("not tested ({why}); "))),
        (None, adj) => gate.push(text(format!("p = {} (adjusted {}); ", format_p(s.test.p), adj.map_or("-".into(), format_p)))),
    }
    gate.extend(verdict_cell(s.test.verdict));
    gate.push(text("."));
    d.push(Block::Para(gate));
    if let Some(sp) = &g.sprt {
        let o = r.options.sprt.unwrap_or_default();
        let what = match (sp.decision, sp.stopped_at_pair) {
            (SprtDecision::Undecided, _) | (_, None) => format!("undecided after all {} pairs ({} discordant, candidate won {})", g.pairs, sp.discordant_seen, sp.candidate_wins),
            (dec, Some(k)) => format!(
                "would stop at pair {k} of {} deciding {} ({} discordant, candidate won {})",
                g.pairs,
                if dec == SprtDecision::CandidateWorse { "candidate worse" } else { "no regression" },
                sp.discordant_seen,
                sp.candidate_wins
            ),
        };
        d.push(Block::Para(vec![text(format!(
            "SPRT on the discordant seeds in episode order (H0: the candidate wins half of them; H1: it wins {}; α = {}, β = {}): {what}; log-likelihood ratio {:.2} against the bounds [{:.2}, {:.2}]. For recorded batches this says when a run of both could have stopped; it does not change the gate.",
            o.p1, o.alpha, o.beta, sp.llr, sp.lower_bound, sp.upper_bound
        ))]));
    }
    d.push(Block::Heading(3, "Metrics".into()));
    let header = ["metric", "better", "pairs", "baseline", "candidate", "Δ mean", &format!("{conf} bootstrap"), "cand. higher/lower", "sign p", "gate p", "adjusted p", "verdict"];
    let rows = g
        .metrics
        .iter()
        .map(|m| {
            let f = |v: f64| format_value(&m.name, v);
            let mut name = vec![Span::Code(m.name.clone())];
            if m.margin > 0.0 {
                name.push(text(format!(" (margin {})", f(m.margin))));
            }
            vec![
                name,
                cell(m.direction.label()),
                cell(m.pairs.to_string()),
                cell(f(m.baseline_mean)),
                cell(f(m.candidate_mean)),
                cell(format!("{}{}", if m.mean_difference > 0.0 { "+" } else { "" }, f(m.mean_difference))),
                cell(format!("[{}, {}]", f(m.interval[0]), f(m.interval[1]))),
                cell(format!("{}/{}", m.candidate_higher, m.candidate_lower)),
                cell(format_p(m.sign_test_p)),
                cell(if m.test.gated { format_p(m.test.p) } else { "-".into() }),
                cell(m.test.adjusted_p.map_or_else(|| m.test.not_gated_because.clone().unwrap_or_default(), format_p)),
                verdict_cell(m.test.verdict),
            ]
        })
        .collect();
    d.push(Block::Table(header.map(String::from).to_vec(), rows));
    d.push(Block::Heading(3, "Flipped seeds".into()));
    if g.flips.is_empty() {
        d.push(Block::Para(vec![text("No seed flipped.")]));
        return;
    }
    let outcome = |s: &FlipSide| format!("{}{}", s.outcome.name(), s.failure_reason.as_ref().map_or(String::new(), |x| format!(": {x}")));
    d.push(Block::Table(
        ["seed", "change", "episode (baseline/candidate)", "baseline", "candidate"].map(String::from).to_vec(),
        g.flips
            .iter()
            .map(|f| {
                let change = match f.change {
                    FlipChange::Lost => vec![Span::Strong("success → failure".into())],
                    FlipChange::Gained => cell("failure → success"),
                };
                vec![vec![Span::Code(f.seed.to_string())], change, cell(format!("{}/{}", f.baseline.episode, f.candidate.episode)), cell(outcome(&f.baseline)), cell(outcome(&f.candidate))]
            })
            .collect(),
    ));
    let mut replay = Vec::new();
    for f in &g.flips {
        match (&f.baseline.replay, &f.candidate.replay) {
            (Some(b), Some(c)) if b == c => replay.push(format!("{b}   # seed {}, with each build", f.seed)),
            (b, c) => {
                for (side, line) in [("baseline", b), ("candidate", c)] {
                    if let Some(line) = line {
                        replay.push(format!("{line}   # seed {}, with the {side} build", f.seed));
                    }
                }
            }
        }
    }
    if !replay.is_empty() {
        d.push(Block::Para(vec![text("Replay (the episode is the last row and recording of the shorter batch; see the notes):")]));
        d.push(Block::Code(replay));
    }
}

fn method(d: &mut Vec<Block>, r: &CompareReport) {
    let o = &r.options;
    let conf = format_confidence(o.confidence);
    let quote = |xs: &[&str]| xs.iter().map(|x| format!("`{x}`")).collect::<Vec<_>>().join(", ");
    d.push(Block::Heading(2, "Method".into()));
    d.push(Block::List(vec![
        vec![text("Pairing: by episode seed within each cell, world and condition set; seeds run by one side only are counted and left out.")],
        vec![text(format!("Success rates: Wilson score intervals ({conf}). Paired difference: Newcombe's hybrid score interval for paired data (method 10). Exact two-sided McNemar test on the discordant seeds (p = 1 when there are none)."))],
        vec![text(match o.success_margin {
            None => "Success gate: McNemar p below α with the candidate worse.".to_string(),
            Some(m) => format!("Success gate with a non-inferiority margin of {:.1} pts: regresses when the Newcombe interval lies entirely below −{:.1} pts; its p-value is the level at which the upper bound reaches −margin.", 100.0 * m, 100.0 * m),
        })],
        vec![text(format!(
            "Metrics (and the collision count): paired differences candidate − baseline over the pairs where both sides measured the metric; paired bootstrap of the mean ({} resamples, seeded, percentile interval at {conf}); gate p = 2·(1 + resamples not worse than the margin)/(B + 1), below α when the 1 − α percentile interval lies on the worse side of the margin (up to the resampling's granularity). Metrics on fewer than {} pairs are not gated. The exact sign test is shown beside it.",
            o.bootstrap_resamples, o.min_metric_pairs
        ))],
        vec![text(format!(
            "Directions by name (first rule wins): informational if the name contains {}; lower is better if it contains {}; higher is better if it contains {}; anything else informational.",
            quote(SIGNED),
            quote(LOWER_IS_BETTER),
            quote(HIGHER_IS_BETTER)
        ))],
        vec![text(match o.correction {
            Correction::Holm => format!(
                "Multiplicity: the gate's family is every gated test of every group ({} here); Holm's step-down correction keeps the chance of any false alarm at α = {}. Tests where no pair differs cannot reject and are left out of the family. Intervals are shown uncorrected, so an interval on the worse side may still pass the gate.",
                r.gate.tests, o.alpha
            ),
            Correction::None => format!("Multiplicity: no correction; each of the {} gated tests is at α = {} (the chance of some false alarm grows with their number).", r.gate.tests, o.alpha),
        })],
        vec![text("Exit status of `celltwin compare`: 0 when nothing regresses significantly, 1 when something does, 2 on bad input.")],
    ]));
}
