//! Seeded placement of look-alike parts on the KR16 cell's table.

use ct_scene::WorldSpec;
use ct_types::{Iso3, PartKind, UnitQuat, Vec3, na, stream_rng};
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// Which parts an episode lays out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PartSet {
    /// The grasping test of the KR16 paper §8.2: a rounded and a pyramidal square, each in
    /// its own workspace region.
    SquarePair,
    /// All eight workpieces at once, anywhere in the workspace regions.
    AllEight,
}

impl PartSet {
    /// Its name on the command line (`square-pair`, `all-eight`).
    pub fn name(self) -> &'static str {
        match self {
            PartSet::SquarePair => "square-pair",
            PartSet::AllEight => "all-eight",
        }
    }

    /// The kinds laid out.
    pub fn kinds(self) -> Vec<PartKind> {
        match self {
            PartSet::SquarePair => vec![PartKind::RoundedSquare, PartKind::PyramidalSquare],
            PartSet::AllEight => PartKind::WORKPIECES.to_vec(),
        }
    }
}

/// A part to put in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// Which part.
    pub kind: PartKind,
    /// Where (resting on the table top, origin on the surface).
    pub world_from_part: Iso3,
    /// The region it was put in, when placed by region.
    pub region: Option<String>,
}

/// Smallest distance between part centres, metres (parts are about 5 cm across).
const MIN_SEPARATION_M: f64 = 0.085;

/// Lays out `set` on the world's first table, drawing from the "placement" stream of
/// `seed`. Square pairs go into two different regions; all eight are scattered over the
/// regions' bounding box with at least 8.5 cm between centres. Parts keep 3 cm from region
/// edges; yaw is uniform.
pub fn place(world: &WorldSpec, set: PartSet, seed: u64) -> Result<Vec<Placement>, String> {
    let table = world.tables.first().ok_or("the world has no table to place parts on")?;
    let regions: Vec<_> = world.regions.iter().filter(|r| world.tables[r.table].name == table.name).collect();
    if regions.is_empty() {
        return Err(format!("table {:?} has no workspace regions", table.name));
    }
    let mut rng = stream_rng(seed, "placement");
    let margin = 0.03;
    let on_table = |x: f64, y: f64, yaw: f64| table.world_from_top * Iso3::from_parts(na::Translation3::new(x, y, 0.0005), UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw));
    let mut out: Vec<Placement> = Vec::new();
    match set {
        PartSet::SquarePair => {
            let mut pool: Vec<usize> = (0..regions.len()).collect();
            for kind in set.kinds() {
                if pool.is_empty() {
                    return Err("fewer regions than parts".into());
                }
                let r = regions[pool.remove(rng.random_range(0..pool.len()))];
                let hx = (r.size_xy_m[0] / 2.0 - margin).max(0.0);
                let hy = (r.size_xy_m[1] / 2.0 - margin).max(0.0);
                let x = r.centre_xy_m[0] + rng.random_range(-hx..=hx);
                let y = r.centre_xy_m[1] + rng.random_range(-hy..=hy);
                let yaw = rng.random_range(0.0..std::f64::consts::TAU);
                out.push(Placement { kind, world_from_part: on_table(x, y, yaw), region: Some(r.name.clone()) });
            }
        }
        PartSet::AllEight => {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for r in &regions {
                for k in 0..2 {
                    lo[k] = lo[k].min(r.centre_xy_m[k] - r.size_xy_m[k] / 2.0 + margin);
                    hi[k] = hi[k].max(r.centre_xy_m[k] + r.size_xy_m[k] / 2.0 - margin);
                }
            }
            let mut xy: Vec<[f64; 2]> = Vec::new();
            for kind in set.kinds() {
                let mut placed = false;
                for _ in 0..2000 {
                    let p = [rng.random_range(lo[0]..=hi[0]), rng.random_range(lo[1]..=hi[1])];
                    if xy.iter().all(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() >= MIN_SEPARATION_M) {
                        let yaw = rng.random_range(0.0..std::f64::consts::TAU);
                        out.push(Placement { kind, world_from_part: on_table(p[0], p[1], yaw), region: None });
                        xy.push(p);
                        placed = true;
                        break;
                    }
                }
                if !placed {
                    return Err(format!("no room for {kind} {MIN_SEPARATION_M} m from the other parts"));
                }
            }
        }
    }
    Ok(out)
}
