//! The report as one self-contained HTML page: inline style, the plot embedded as a data URI.

use super::CompareReport;
use super::document::{Block, Span, build};

const STYLE: &str = "body{font-family:system-ui,sans-serif;max-width:72rem;margin:2rem auto;padding:0 1rem;color:#222;line-height:1.45}\
table{border-collapse:collapse;margin:0.5rem 0 1rem}th,td{border:1px solid #ccc;padding:0.25rem 0.5rem;text-align:left;vertical-align:top}\
th{background:#f3f3f3}code,pre{font-family:ui-monospace,monospace;font-size:0.9em}pre{background:#f6f6f6;padding:0.5rem;overflow-x:auto}\
.bad{color:#b00020}.good{color:#1b7f3b}img{max-width:100%;border:1px solid #ddd}";

/// `r` as HTML, with `png` (the plot's bytes) embedded when given.
pub fn render(r: &CompareReport, png: Option<&[u8]>) -> String {
    let mut out = format!("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>celltwin compare</title>\n<style>{STYLE}</style>\n</head>\n<body>\n");
    for block in build(r) {
        match block {
            Block::Heading(level, t) => out.push_str(&format!("<h{level}>{}</h{level}>\n", escape(&t))),
            Block::Para(spans) => out.push_str(&format!("<p>{}</p>\n", spans_html(&spans))),
            Block::Table(header, rows) => {
                out.push_str("<table>\n<tr>");
                for h in header {
                    out.push_str(&format!("<th>{}</th>", escape(&h)));
                }
                out.push_str("</tr>\n");
                for row in rows {
                    out.push_str("<tr>");
                    for c in row {
                        out.push_str(&format!("<td>{}</td>", spans_html(&c)));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>\n");
            }
            Block::List(items) => {
                out.push_str("<ul>\n");
                for item in items {
                    out.push_str(&format!("<li>{}</li>\n", spans_html(&item)));
                }
                out.push_str("</ul>\n");
            }
            Block::Code(lines) => out.push_str(&format!("<pre>{}</pre>\n", escape(&lines.join("\n")))),
            Block::Plot => match png {
                Some(bytes) => out.push_str(&format!("<p><img alt=\"success rates with Wilson intervals, baseline and candidate, per group\" src=\"data:image/png;base64,{}\"></p>\n", base64(bytes))),
                None => out.push_str("<p>(The plot could not be drawn.)</p>\n"),
            },
        }
    }
    out.push_str("</body>\n</html>\n");
    out
}

fn spans_html(spans: &[Span]) -> String {
    spans
        .iter()
        .map(|s| match s {
            Span::Text(t) => escape(t),
            Span::Strong(t) => format!("<strong>{}</strong>", escape(t)),
            Span::Code(t) => format!("<code>{}</code>", escape(t)),
            Span::Bad(t) => format!("<strong class=\"bad\">{}</strong>", escape(t)),
            Span::Good(t) => format!("<strong class=\"good\">{}</strong>", escape(t)),
        })
        .collect()
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Standard base64 with padding (RFC 4648).
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (i, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            if i <= chunk.len() {
                out.push(ALPHABET[((n >> shift) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (input, expected) in [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE="), ("foobar", "Zm9vYmFy")] {
            assert_eq!(base64(input.as_bytes()), expected);
        }
        assert_eq!(escape("<a & \"b\">"), "&lt;a &amp; &quot;b&quot;&gt;");
    }
}
