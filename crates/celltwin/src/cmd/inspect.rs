//! `celltwin inspect REC.rrd`: what a recording holds — its recordings (one per episode),
//! their entities with chunk and row counts, and the span of simulated time.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

/// Arguments of `celltwin inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The `.rrd` file.
    pub rrd: PathBuf,
    /// List every entity of every recording (default: a line per recording).
    #[arg(long)]
    pub entities: bool,
}

/// Runs `celltwin inspect`.
pub fn run(args: &InspectArgs) -> Result<()> {
    let contents = ct_recorder::read_rrd(&args.rrd)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    match write_listing(&mut out, args, &contents).and_then(|()| out.flush()) {
        // `celltwin inspect … | head` closes the pipe early: not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}

fn write_listing(out: &mut impl Write, args: &InspectArgs, contents: &ct_recorder::RrdContents) -> std::io::Result<()> {
    let layout = match contents.blueprints {
        0 => String::new(),
        1 => ", with a viewer layout".to_string(),
        n => format!(", with {n} viewer layouts"),
    };
    writeln!(out, "{}: {} recording(s){layout}", args.rrd.display(), contents.recordings.len())?;
    for r in &contents.recordings {
        let rows: usize = r.entities.values().map(|e| e.rows).sum();
        let span = r.sim_time_s.map(|(a, b)| format!("sim_time {a:.2}–{b:.2} s")).unwrap_or_else(|| "no sim_time".into());
        writeln!(out, "  {} ({}): {} entities, {rows} rows, {span}", r.recording_id, r.application_id, r.entities.len())?;
        if args.entities {
            for (path, e) in &r.entities {
                writeln!(out, "    {path}: {} chunk(s), {} row(s), {}", e.chunks, e.rows, e.components.join(", "))?;
            }
        }
    }
    Ok(())
}
