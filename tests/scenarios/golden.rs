//! Golden digests: one short episode per cell, hashed part by part — the images it rendered
//! and perceived, the physics states it showed, what perception and planning drew, and its
//! scores — equal on a rayon pool of 1 thread and, with the cell assembled from its
//! preparation stored as JSON (what `celltwin run`'s cache keeps), of 2, and equal to the
//! digests committed in `tests/golden/digests.txt`. A change that alters any cell's results fails here, naming the
//! cell and the part that changed, until the golden file is updated on purpose:
//!
//! ```sh
//! CELLTWIN_BLESS=1 cargo test --release -p celltwin-scenarios --test scenarios golden
//! ```
//!
//! The hash is FNV-1a 64 (`ct_types::Fnv64`) over canonical bytes written here: exact bit
//! patterns of floats, little-endian integers, strings with their length; the record goes in
//! as its JSON value walked with sorted keys (wall-clock fields removed). Nothing depends on
//! the standard library's hasher or on map order.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Arc;

use celltwin_scenarios::{repo_root, world};
use ct_episode::{Boxes3D, CellOptions, EpisodeRecord, ImageLayer, Observer, Overlay2D};
use ct_types::{CameraIntrinsics, Fnv64, Iso3, Point3, SceneSnapshot};

/// The parts of an episode's digest, in the golden file's order.
const PARTS: [&str; 4] = ["images", "states", "drawings", "scores"];

/// One running digest with the number of items fed to it.
#[derive(Clone, Debug, Default)]
struct Part {
    hash: Fnv64,
    items: u64,
}

impl Part {
    fn bytes(&mut self, b: &[u8]) {
        self.hash.write(b);
    }
    fn str(&mut self, s: &str) {
        self.hash.write_u64(s.len() as u64);
        self.hash.write(s.as_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.hash.write_u64(x);
    }
    fn f64(&mut self, x: f64) {
        self.hash.write_f64(x);
    }
    fn f64s(&mut self, xs: &[f64]) {
        self.u64(xs.len() as u64);
        for &x in xs {
            self.f64(x);
        }
    }
    fn pose(&mut self, p: &Iso3) {
        let (t, q) = (p.translation.vector, p.rotation.quaternion().coords);
        self.f64s(&[t.x, t.y, t.z, q.x, q.y, q.z, q.w]);
    }
    fn point(&mut self, p: &Point3) {
        self.f64s(&[p.x, p.y, p.z]);
    }
}

/// An observer that digests everything an episode shows it.
#[derive(Debug, Default)]
struct DigestObserver {
    parts: BTreeMap<&'static str, Part>,
}

impl DigestObserver {
    fn part(&mut self, name: &'static str) -> &mut Part {
        let p = self.parts.entry(name).or_default();
        p.items += 1;
        p
    }

    /// The episode's record, without its wall time, into `scores`.
    fn record(&mut self, record: &EpisodeRecord) {
        let value = serde_json::to_value(record.deterministic()).expect("a record serialises");
        let part = self.part("scores");
        canonical(part, &value);
    }

    /// `(part, digest, items)` in [`PARTS`] order.
    fn finish(&self) -> Vec<(&'static str, u64, u64)> {
        PARTS.iter().map(|&name| self.parts.get(name).map_or((name, Fnv64::new().finish(), 0), |p| (name, p.hash.finish(), p.items))).collect()
    }
}

/// A JSON value as canonical bytes: a tag per type, numbers by their exact bits, object keys
/// sorted.
fn canonical(part: &mut Part, v: &serde_json::Value) {
    use serde_json::Value;
    match v {
        Value::Null => part.bytes(b"n"),
        Value::Bool(b) => part.bytes(if *b { b"t" } else { b"f" }),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                part.bytes(b"u");
                part.u64(u);
            } else if let Some(i) = n.as_i64() {
                part.bytes(b"i");
                part.u64(i as u64);
            } else {
                part.bytes(b"d");
                part.f64(n.as_f64().expect("a JSON number is an f64"));
            }
        }
        Value::String(s) => {
            part.bytes(b"s");
            part.str(s);
        }
        Value::Array(a) => {
            part.bytes(b"a");
            part.u64(a.len() as u64);
            for x in a {
                canonical(part, x);
            }
        }
        Value::Object(m) => {
            part.bytes(b"o");
            part.u64(m.len() as u64);
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            for k in keys {
                part.str(k);
                canonical(part, &m[k]);
            }
        }
    }
}

impl Observer for DigestObserver {
    fn time(&mut self, sim_time_s: f64) {
        let p = self.part("states");
        p.bytes(b"time");
        p.f64(sim_time_s);
    }

    fn scene(&mut self, s: &SceneSnapshot) {
        let p = self.part("states");
        p.bytes(b"scene");
        p.f64(s.time_s);
        p.u64(s.bodies.len() as u64);
        for b in &s.bodies {
            p.u64(u64::from(b.id.0));
            p.str(&b.name);
            p.pose(&b.world_from_body);
            p.f64s(&b.linear_velocity);
            p.f64s(&b.angular_velocity);
        }
        for r in &s.robots {
            p.str(&r.robot);
            p.f64s(&r.positions);
            p.f64s(&r.velocities);
        }
        for sensor in &s.sensors {
            p.str(&sensor.name);
            p.pose(&sensor.world_from_sensor);
        }
    }

    fn camera(&mut self, camera: &str, k: &CameraIntrinsics, world_from_camera: &Iso3) {
        let p = self.part("states");
        p.bytes(b"camera");
        p.str(camera);
        p.str(&serde_json::to_string(k).expect("intrinsics serialise"));
        p.pose(world_from_camera);
    }

    fn image(&mut self, camera: &str, name: &str, image: ImageLayer<'_>) {
        let p = self.part("images");
        p.str(camera);
        p.str(name);
        let (tag, w, h): (&[u8], usize, usize) = match image {
            ImageLayer::Gray(i) => (b"gray", i.width(), i.height()),
            ImageLayer::Depth(i) => (b"depth", i.width(), i.height()),
            ImageLayer::Scalar(i) => (b"scalar", i.width(), i.height()),
            ImageLayer::Labels(i) => (b"labels", i.width(), i.height()),
            ImageLayer::Mask(i) => (b"mask", i.width(), i.height()),
        };
        p.bytes(tag);
        p.u64(w as u64);
        p.u64(h as u64);
        match image {
            ImageLayer::Gray(i) => p.bytes(i.as_slice()),
            ImageLayer::Depth(i) | ImageLayer::Scalar(i) => {
                for x in i.as_slice() {
                    p.bytes(&x.to_bits().to_le_bytes());
                }
            }
            ImageLayer::Labels(i) => {
                for x in i.as_slice() {
                    p.bytes(&x.to_le_bytes());
                }
            }
            ImageLayer::Mask(i) => {
                for &x in i.as_slice() {
                    p.bytes(&[u8::from(x)]);
                }
            }
        }
    }

    fn overlay(&mut self, camera: &str, image: &str, name: &str, o: &Overlay2D) {
        let p = self.part("drawings");
        for s in [camera, image, name] {
            p.str(s);
        }
        p.u64(o.contours.len() as u64);
        for c in &o.contours {
            p.f64s(&c.iter().flat_map(|q| q.map(f64::from)).collect::<Vec<_>>());
        }
        p.f64s(&o.points.iter().flat_map(|q| q.map(f64::from)).collect::<Vec<_>>());
        for l in &o.labels {
            p.str(l);
        }
        p.bytes(&o.rgb);
    }

    fn points(&mut self, name: &str, points: &[Point3], labels: &[String], rgb: [u8; 3]) {
        let p = self.part("drawings");
        p.str(name);
        p.u64(points.len() as u64);
        for q in points {
            p.point(q);
        }
        for l in labels {
            p.str(l);
        }
        p.bytes(&rgb);
    }

    fn path(&mut self, name: &str, points: &[Point3], rgb: [u8; 3]) {
        self.points(name, points, &[], rgb);
    }

    fn boxes(&mut self, name: &str, b: &Boxes3D) {
        let p = self.part("drawings");
        p.str(name);
        for (pose, half) in b.poses.iter().zip(&b.half_extents) {
            p.pose(pose);
            p.f64s(half);
        }
        for l in &b.labels {
            p.str(l);
        }
        p.bytes(&b.rgb);
    }

    fn axes(&mut self, name: &str, poses: &[Iso3], length_m: f64) {
        let p = self.part("drawings");
        p.str(name);
        for q in poses {
            p.pose(q);
        }
        p.f64(length_m);
    }

    fn tool(&mut self, tcp: &Iso3) {
        let p = self.part("states");
        p.bytes(b"tool");
        p.pose(tcp);
    }

    fn score(&mut self, name: &str, value: f64) {
        let p = self.part("scores");
        p.str(name);
        p.f64(value);
    }

    fn note(&mut self, text: &str) {
        let p = self.part("drawings");
        p.bytes(b"note");
        p.str(text);
    }
}

/// The golden episodes: (name, world file, options, episode index). Each short: the KR16
/// pick of the square pair, a bin of 3 parts, 14 s of the Meka cell (its first cylinder comes
/// into view and into reach, so perception, tracking and the MPC are all in the digest).
fn golden_cases() -> Vec<(&'static str, &'static str, CellOptions, usize)> {
    vec![
        ("kr16_stereo", "kr16_stereo.toml", CellOptions::default(), 0),
        ("bin_picking", "bin_picking.toml", CellOptions { heap_parts: Some(3), ..CellOptions::default() }, 0),
        ("meka_conveyor", "meka_conveyor.toml", CellOptions { duration_s: Some(14.0), ..CellOptions::default() }, 0),
    ]
}

/// One line per (cell, part): `cell part digest items`.
type Digests = Vec<(String, &'static str, u64, u64)>;

/// Runs `case`'s episode on a pool of `threads` threads and digests it.
fn digest_episode(cell: &dyn ct_episode::Cell, name: &str, episode: usize, seed: u64, threads: usize) -> Digests {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
    let mut obs = DigestObserver::default();
    let record = pool.install(|| cell.run_episode(episode, seed, &mut obs));
    obs.record(&record);
    eprintln!("golden {name} on {threads} thread(s): {:?} ({:?}), {:.1} s simulated", record.outcome, record.failure_reason, record.sim_time_s);
    obs.finish().into_iter().map(|(part, h, n)| (name.to_string(), part, h, n)).collect()
}

fn golden_path() -> std::path::PathBuf {
    repo_root().join("tests/golden/digests.txt")
}

fn golden_text(digests: &Digests) -> String {
    let mut s = String::from(
        "# Golden digests of one episode per cell: FNV-1a 64 of each part, and the items hashed.\n\
         # Written by tests/scenarios/golden.rs; update on purpose, after a change meant to alter results:\n\
         #   CELLTWIN_BLESS=1 cargo test --release -p celltwin-scenarios --test scenarios golden\n",
    );
    for (cell, part, h, n) in digests {
        let _ = writeln!(s, "{cell} {part} {h:016x} {n}");
    }
    s
}

/// `(cell, part) → (digest, items)` of a golden file's text.
fn parse_golden(text: &str) -> BTreeMap<(String, String), (u64, u64)> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let [cell, part, h, n] = f[..] else { panic!("{}: malformed line {l:?}", golden_path().display()) };
            let h = u64::from_str_radix(h, 16).unwrap_or_else(|e| panic!("{}: {l:?}: {e}", golden_path().display()));
            let n = n.parse().unwrap_or_else(|e| panic!("{}: {l:?}: {e}", golden_path().display()));
            ((cell.to_string(), part.to_string()), (h, n))
        })
        .collect()
}

#[test]
fn golden_digests_of_one_episode_per_cell_are_equal_on_1_and_2_threads_and_to_the_committed_ones() {
    let mut all: Digests = Vec::new();
    for (name, file, options, episode) in golden_cases() {
        let spec = Arc::new(world(file));
        let seed = spec.seed;
        // Prepared as `ct_episode::prepare` does (measured, then assembled), and assembled again
        // from the measurements written as JSON and read back, as `celltwin run`'s cache of
        // prepared cells does: the second runs on 2 threads, so the one comparison checks that
        // neither the thread count nor the cache changes a bit of the episode.
        let measured = ct_episode::measure(&spec, seed, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let json = measured.round_trips().unwrap_or_else(|e| panic!("{name}: the preparation does not round-trip through JSON: {e}"));
        let cell = ct_episode::assemble(spec.clone(), &options, None, measured).unwrap_or_else(|e| panic!("{name}: {e}"));
        let read_back = ct_episode::Measured::from_json(&json).unwrap_or_else(|e| panic!("{name}: {e}"));
        let stored = ct_episode::assemble(spec, &options, None, read_back).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(stored.preparation(), cell.preparation(), "{name}: the stored preparation reports otherwise");
        let one = digest_episode(cell.as_ref(), name, episode, seed, 1);
        let two = digest_episode(stored.as_ref(), name, episode, seed, 2);
        let differ: Vec<&str> = one.iter().zip(&two).filter(|(a, b)| a != b).map(|(a, _)| a.1).collect();
        assert!(
            differ.is_empty(),
            "{name}: episode {episode} differs between the cell as prepared, on 1 thread, and the cell assembled from its preparation stored as JSON, on 2 threads, in {differ:?}: {one:x?} vs {two:x?}"
        );
        // The preparation (calibration residuals, training) is part of what the episode ran on.
        let mut prep = Part::default();
        canonical(&mut prep, &cell.preparation());
        all.push((name.to_string(), "preparation", prep.hash.finish(), 1));
        all.extend(one);
    }
    let path = golden_path();
    if std::env::var_os("CELLTWIN_BLESS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().expect("tests/golden")).expect("creates tests/golden");
        std::fs::write(&path, golden_text(&all)).expect("writes the golden file");
        eprintln!("CELLTWIN_BLESS=1: wrote {}", path.display());
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}; create it with CELLTWIN_BLESS=1 cargo test --release -p celltwin-scenarios --test scenarios golden", path.display()));
    let golden = parse_golden(&text);
    let mut changed = Vec::new();
    for (cell, part, h, n) in &all {
        match golden.get(&(cell.clone(), part.to_string())) {
            Some(&(gh, gn)) if gh == *h && gn == *n => {}
            Some(&(gh, gn)) => changed.push(format!("{cell} {part}: {h:016x} ({n} items), golden {gh:016x} ({gn} items)")),
            None => changed.push(format!("{cell} {part}: {h:016x}, not in the golden file")),
        }
    }
    let ours: std::collections::BTreeSet<(String, String)> = all.iter().map(|(c, p, _, _)| (c.clone(), p.to_string())).collect();
    changed.extend(golden.keys().filter(|k| !ours.contains(*k)).map(|(c, p)| format!("{c} {p}: in the golden file, not digested")));
    assert!(
        changed.is_empty(),
        "results changed against {}:\n  {}\nIf the change is meant to alter results, update the golden file on purpose: CELLTWIN_BLESS=1 cargo test --release -p celltwin-scenarios --test scenarios golden",
        path.display(),
        changed.join("\n  ")
    );
}
