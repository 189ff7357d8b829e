//! Ground truth of a bin-picking episode, for scoring only: where every part is, which part
//! lies under a grasp point, which parts are in the bin and which in the tray, and how much
//! of each part the sensor sees.

use ct_physics::SimWorld;
use ct_render::SensorFrame;
use ct_scene::BinSpec;
use ct_types::{InstanceId, Iso3, PartKind, Point3};

/// Whether the point `p` (world) lies inside `bin`'s inner volume, up to `above_rim_m` above
/// its rim.
pub fn inside(bin: &BinSpec, p: &Point3, above_rim_m: f64) -> bool {
    let local = bin.world_from_floor.inverse() * p;
    let [x, y, h] = bin.inner_size_m;
    local.x.abs() <= x / 2.0 && local.y.abs() <= y / 2.0 && local.z >= -0.01 && local.z <= h + above_rim_m
}

/// The centre of a part's bounding box in the world.
pub fn part_centre(kind: PartKind, world_from_part: &Iso3) -> Point3 {
    let b = kind.model().mesh.aabb();
    world_from_part * Point3::new((b.min[0] + b.max[0]) / 2.0, (b.min[1] + b.max[1]) / 2.0, (b.min[2] + b.max[2]) / 2.0)
}

/// Parts whose centre is inside `bin` now: `(id, kind, pose)`.
pub fn parts_in(world: &SimWorld, bin: &BinSpec, above_rim_m: f64) -> Vec<(InstanceId, PartKind, Iso3)> {
    world.parts().into_iter().filter(|(_, k, pose, _)| inside(bin, &part_centre(*k, pose), above_rim_m)).map(|(id, k, pose, _)| (id, k, pose)).collect()
}

/// The body the sensor saw at pixel `(u, v)` of `frame` (its ground-truth instance image).
pub fn body_at(frame: &SensorFrame, u: f64, v: f64) -> Option<InstanceId> {
    let img = &frame.ground_truth.instance;
    let (x, y) = (u.round(), v.round());
    if x < 0.0 || y < 0.0 || x >= img.width() as f64 || y >= img.height() as f64 {
        return None;
    }
    let id = *img.get(x as usize, y as usize);
    (id != 0).then_some(InstanceId(id))
}
