//! The report in Markdown.

use super::CompareReport;
use super::document::{Block, Span, build};

/// `r` as Markdown; the plot is an image link to `plot` when given.
pub fn render(r: &CompareReport, plot: Option<&str>) -> String {
    let mut out = String::new();
    for block in build(r) {
        match block {
            Block::Heading(level, t) => out.push_str(&format!("{} {}\n\n", "#".repeat(level as usize), t)),
            Block::Para(spans) => out.push_str(&format!("{}\n\n", spans_md(&spans, false))),
            Block::Table(header, rows) => {
                out.push_str(&format!("| {} |\n", header.iter().map(|h| escape(h, true)).collect::<Vec<_>>().join(" | ")));
                out.push_str(&format!("|{}\n", "---|".repeat(header.len())));
                for row in rows {
                    out.push_str(&format!("| {} |\n", row.iter().map(|c| spans_md(c, true)).collect::<Vec<_>>().join(" | ")));
                }
                out.push('\n');
            }
            Block::List(items) => {
                for item in items {
                    out.push_str(&format!("- {}\n", spans_md(&item, false)));
                }
                out.push('\n');
            }
            Block::Code(lines) => out.push_str(&format!("```sh\n{}\n```\n\n", lines.join("\n"))),
            Block::Plot => {
                if let Some(p) = plot {
                    out.push_str(&format!("![success rates with Wilson intervals, baseline and candidate, per group]({p})\n\n"));
                }
            }
        }
    }
    out.truncate(out.trim_end().len());
    out.push('\n');
    out
}

fn spans_md(spans: &[Span], in_table: bool) -> String {
    spans
        .iter()
        .map(|s| match s {
            Span::Text(t) => escape(t, in_table),
            Span::Strong(t) | Span::Bad(t) | Span::Good(t) => format!("**{}**", escape(t, in_table)),
            Span::Code(t) => format!("`{}`", t.replace('`', "'")),
        })
        .collect()
}

fn escape(t: &str, in_table: bool) -> String {
    let t = t.replace('*', "\\*");
    if in_table { t.replace('|', "\\|") } else { t }
}
