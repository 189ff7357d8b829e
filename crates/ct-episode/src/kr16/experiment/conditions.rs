//! The test conditions of the recognition experiment, as modified copies of the cell's world:
//! lighting by day and time of day, the table tilted, the camera moved closer, and where on
//! the table a part goes.

use ct_scene::{RegionSpec, TableSpec};
use ct_types::light::{LightKind, Lighting};
use ct_types::sensor::{Mount, SensorConfig};
use ct_types::{Iso3, UnitQuat, Vec3, na, stream_rng};
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// The paper's three test times (9:00, 13:00, 18:00).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeOfDay {
    /// 9:00: daylight from the +y side of the table, bright ambient light.
    Morning,
    /// 13:00: every reflector up, even and strong light.
    Noon,
    /// 18:00: dim, a low light from the −y side, little ambient light.
    Evening,
    /// The lighting as installed (the training lighting), for the control row.
    Installed,
}

impl TimeOfDay {
    /// The three times in clock order.
    pub const ALL: [Self; 3] = [Self::Morning, Self::Noon, Self::Evening];

    /// The clock time the paper tested at.
    pub fn clock(self) -> &'static str {
        match self {
            Self::Morning => "09:00",
            Self::Noon => "13:00",
            Self::Evening => "18:00",
            Self::Installed => "as installed",
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Morning => "morning",
            Self::Noon => "noon",
            Self::Evening => "evening",
            Self::Installed => "installed",
        }
    }
}

/// The nominal settings of one time of day, before a day's variation.
struct Nominal {
    /// Ambient irradiance.
    ambient: f64,
    /// Dimmer of the reflectors on the +y and on the −y side of the table.
    dimmer_plus_y: f64,
    dimmer_minus_y: f64,
    /// Height above the table top of the reflectors on each side, as a fraction of the
    /// installed height.
    height_plus_y: f64,
    height_minus_y: f64,
    /// Horizontal distance from the table centre of the reflectors on each side, as a
    /// fraction of the installed distance.
    reach_plus_y: f64,
    reach_minus_y: f64,
}

fn nominal(time: TimeOfDay) -> Option<Nominal> {
    Some(match time {
        TimeOfDay::Installed => return None,
        TimeOfDay::Morning => Nominal {
            ambient: 0.18,
            dimmer_plus_y: 0.95,
            dimmer_minus_y: 0.25,
            height_plus_y: 0.75,
            height_minus_y: 1.0,
            reach_plus_y: 1.15,
            reach_minus_y: 1.0,
        },
        TimeOfDay::Noon => Nominal {
            ambient: 0.14,
            dimmer_plus_y: 1.0,
            dimmer_minus_y: 1.0,
            height_plus_y: 1.0,
            height_minus_y: 1.0,
            reach_plus_y: 1.0,
            reach_minus_y: 1.0,
        },
        TimeOfDay::Evening => Nominal {
            ambient: 0.03,
            dimmer_plus_y: 0.1,
            dimmer_minus_y: 0.6,
            height_plus_y: 1.0,
            height_minus_y: 0.5,
            reach_plus_y: 1.0,
            reach_minus_y: 1.3,
        },
    })
}

/// The lighting of `day` (0-based) at `time`, made from the cell's installed `base` lighting:
/// each reflector's dimmer, position and aim, and the ambient level, follow the time of day
/// (see [`TimeOfDay`]); each day varies them at random (dimmers ±0.08, positions ±8 cm per
/// axis, aim points ±5 cm, ambient ×0.8–1.25), drawn from the stream
/// `"kr16-recognition/lighting/day<d>/<time>"` of `seed`. `centre` is the world point the
/// reflectors are aimed around (the table-top centre); "+y side" is relative to it.
/// [`TimeOfDay::Installed`] is `base` itself.
pub fn time_of_day_lighting(base: &Lighting, centre: [f64; 3], day: usize, time: TimeOfDay, seed: u64) -> Lighting {
    let Some(n) = nominal(time) else { return base.clone() };
    let mut rng = stream_rng(seed, &format!("kr16-recognition/lighting/day{day}/{}", time.name()));
    let mut out = base.clone();
    out.ambient = n.ambient * rng.random_range(0.8..1.25);
    for light in &mut out.lights {
        let plus_y = light.position[1] >= centre[1];
        let (dimmer, height, reach) = if plus_y { (n.dimmer_plus_y, n.height_plus_y, n.reach_plus_y) } else { (n.dimmer_minus_y, n.height_minus_y, n.reach_minus_y) };
        light.dimmer = (dimmer + rng.random_range(-0.08..0.08)).clamp(0.02, 1.0);
        let p = light.position;
        light.position = [
            centre[0] + (p[0] - centre[0]) * reach + rng.random_range(-0.08..0.08),
            centre[1] + (p[1] - centre[1]) * reach + rng.random_range(-0.08..0.08),
            centre[2] + (p[2] - centre[2]) * height + rng.random_range(-0.08..0.08),
        ];
        if let LightKind::Spot { target, .. } = &mut light.kind {
            target[0] += rng.random_range(-0.05..0.05);
            target[1] += rng.random_range(-0.05..0.05);
        }
    }
    out
}

/// `table` with its top tilted by `slope_deg` about its x axis, as `ct-scene` builds a
/// sloped table from its level top.
pub fn sloped_table(table: &TableSpec, slope_deg: f64) -> TableSpec {
    let tilt = Iso3::from_parts(na::Translation3::identity(), UnitQuat::from_axis_angle(&Vec3::x_axis(), slope_deg.to_radians()));
    TableSpec { world_from_top: table.world_from_level_top * tilt, slope_deg, ..table.clone() }
}

/// Distance from the camera of `sensor` to the top of `table` along its optical axis
/// (`+z`), metres; `None` if the axis does not meet the top's plane in front of the camera
/// or the sensor is not mounted on the world.
pub fn axis_distance_m(sensor: &SensorConfig, table: &TableSpec) -> Option<f64> {
    if sensor.mount != Mount::World {
        return None;
    }
    let origin = sensor.mount_from_sensor.translation.vector;
    let axis = sensor.mount_from_sensor.rotation * Vec3::z();
    let normal = table.world_from_top.rotation * Vec3::z();
    let point = table.world_from_top.translation.vector;
    let along = normal.dot(&axis);
    if along.abs() < 1e-9 {
        return None;
    }
    let t = normal.dot(&(point - origin)) / along;
    (t > 0.0).then_some(t)
}

/// `sensor` moved `closer` (a fraction, 0.4 = 40 %) of its distance to `table` along its
/// optical axis, as the paper's scale tests approached the camera to the objects.
pub fn closer_sensor(sensor: &SensorConfig, table: &TableSpec, closer: f64) -> Result<SensorConfig, String> {
    if !(0.0..0.9).contains(&closer) {
        return Err(format!("the camera can move 0 to 90 % closer, not {:.0} %", closer * 100.0));
    }
    let d = axis_distance_m(sensor, table).ok_or_else(|| format!("sensor {:?}: its optical axis does not meet table {:?} (or it is not mounted on the world)", sensor.name, table.name))?;
    let mut out = sensor.clone();
    out.mount_from_sensor = sensor.mount_from_sensor * Iso3::translation(0.0, 0.0, closer * d);
    Ok(out)
}

/// Where the optical axis of `sensor` meets the top of `table`, in the table-top frame
/// (x, y), metres.
pub fn axis_point_on_top(sensor: &SensorConfig, table: &TableSpec) -> Option<[f64; 2]> {
    let d = axis_distance_m(sensor, table)?;
    let world = sensor.mount_from_sensor * na::Point3::new(0.0, 0.0, d);
    let local = table.world_from_top.inverse() * world;
    Some([local.x, local.y])
}

/// Margin kept from a region's edge, metres.
const REGION_MARGIN_M: f64 = 0.03;

/// A part pose at a uniformly random place in `region` (keeping 3 cm from its edges) with a
/// uniformly random yaw, resting on `table`. With the camera moved `closer` (a fraction),
/// the place is pulled toward `axis_xy` (the optical axis on the table top) by the same
/// factor, so that it appears where the region appeared from the installed camera: at 40 %
/// closer the outer regions would otherwise leave the field of view.
pub fn place_in_region(table: &TableSpec, region: &RegionSpec, axis_xy: [f64; 2], closer: f64, rng: &mut ct_types::SimRng) -> Iso3 {
    let hx = (region.size_xy_m[0] / 2.0 - REGION_MARGIN_M).max(0.0);
    let hy = (region.size_xy_m[1] / 2.0 - REGION_MARGIN_M).max(0.0);
    let x = region.centre_xy_m[0] + if hx > 0.0 { rng.random_range(-hx..=hx) } else { 0.0 };
    let y = region.centre_xy_m[1] + if hy > 0.0 { rng.random_range(-hy..=hy) } else { 0.0 };
    let yaw = rng.random_range(0.0..std::f64::consts::TAU);
    let k = 1.0 - closer;
    let (x, y) = (axis_xy[0] + k * (x - axis_xy[0]), axis_xy[1] + k * (y - axis_xy[1]));
    table.world_from_top * Iso3::from_parts(na::Translation3::new(x, y, 0.0005), UnitQuat::from_axis_angle(&Vec3::z_axis(), yaw))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::light::Light;
    use ct_types::sensor::{SensorModel, StereoConfig};

    fn table(slope_deg: f64) -> TableSpec {
        let level = Iso3::translation(1.3, 0.0, 0.45);
        sloped_table(
            &TableSpec { name: "table".into(), world_from_top: level, world_from_level_top: level, size_m: [0.8, 1.0], thickness_m: 0.04, slope_deg: 0.0, albedo: 0.12, friction: 0.6 },
            slope_deg,
        )
    }

    /// The KR16 cell's camera: 0.80 m above the table top, looking straight down.
    fn camera() -> SensorConfig {
        SensorConfig {
            name: "bumblebee2".into(),
            mount: Mount::World,
            mount_from_sensor: ct_types::iso_from_xyz_rpy([1.3, -0.06, 1.25], [std::f64::consts::PI, 0.0, std::f64::consts::FRAC_PI_2]),
            model: SensorModel::Stereo(StereoConfig::default()),
        }
    }

    #[test]
    fn a_25_degree_slope_tilts_the_table_normal_by_25_degrees() {
        for slope in [0.0, 5.0, 25.0] {
            let t = table(slope);
            let normal = t.world_from_top.rotation * Vec3::z();
            let angle = normal.angle(&Vec3::z()).to_degrees();
            assert!((angle - slope).abs() < 1e-9, "slope {slope}: normal tilted by {angle}°");
            // About the table's x axis: the normal leans in y, not in x.
            assert!(normal.x.abs() < 1e-12);
            // The centre of the top stays where it was.
            assert!((t.world_from_top.translation.vector - t.world_from_level_top.translation.vector).norm() < 1e-12);
        }
    }

    #[test]
    fn a_40_percent_closer_camera_is_at_0_6_times_the_distance() {
        let (cam, t) = (camera(), table(0.0));
        let d0 = axis_distance_m(&cam, &t).expect("axis meets the table");
        assert!((d0 - 0.80).abs() < 1e-9, "{d0}");
        for closer in [0.1, 0.2, 0.3, 0.4] {
            let moved = closer_sensor(&cam, &t, closer).expect("moves");
            let d = axis_distance_m(&moved, &t).expect("axis meets the table");
            assert!((d - (1.0 - closer) * d0).abs() < 1e-9, "{closer}: {d}");
            // Along the axis: same orientation, same axis point on the table.
            assert!(moved.mount_from_sensor.rotation.angle_to(&cam.mount_from_sensor.rotation) < 1e-12);
            let (a, b) = (axis_point_on_top(&cam, &t).expect("a"), axis_point_on_top(&moved, &t).expect("b"));
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
        }
        assert!(closer_sensor(&cam, &t, 0.95).is_err());
    }

    #[test]
    fn places_pulled_toward_the_axis_keep_their_image_position() {
        let (cam, t) = (camera(), table(0.0));
        let axis = axis_point_on_top(&cam, &t).expect("axis");
        let region = RegionSpec { name: "r3".into(), table: 0, centre_xy_m: [-0.12, 0.24], size_xy_m: [0.2, 0.2] };
        let intr = StereoConfig::default().intrinsics();
        let seen = |sensor: &SensorConfig, closer: f64| {
            let mut rng = stream_rng(5, "test");
            let pose = place_in_region(&t, &region, axis, closer, &mut rng);
            let p = sensor.mount_from_sensor.inverse() * na::Point3::from(pose.translation.vector);
            intr.project(&p).expect("in front")
        };
        let at = seen(&cam, 0.0);
        let moved = closer_sensor(&cam, &t, 0.4).expect("moves");
        let closer = seen(&moved, 0.4);
        // Exactly for points on the top; the part's origin 0.5 mm above it moves 0.1 px.
        assert!((at[0] - closer[0]).abs() < 0.2 && (at[1] - closer[1]).abs() < 0.2, "{at:?} vs {closer:?}");
        assert!(closer[0] > 0.0 && closer[0] < 640.0 && closer[1] > 0.0 && closer[1] < 480.0);
    }

    fn lights() -> Lighting {
        let spot = |name: &str, x: f64, y: f64, dimmer: f64| Light {
            name: name.into(),
            position: [x, y, 1.5],
            kind: LightKind::Spot { target: [1.3, 0.0, 0.45], cone_half_angle_deg: 35.0, penumbra_deg: 12.0 },
            intensity: 2.2,
            dimmer,
            shadows: true,
        };
        Lighting { ambient: 0.08, lights: vec![spot("ne", 1.85, 0.75, 0.8), spot("nw", 1.85, -0.75, 0.8), spot("se", 0.75, 0.75, 0.6), spot("sw", 0.75, -0.75, 0.6)] }
    }

    #[test]
    fn times_of_day_differ_as_described_and_days_vary_them() {
        let centre = [1.3, 0.0, 0.45];
        let base = lights();
        let at = |day, time| time_of_day_lighting(&base, centre, day, time, 16);
        let (m, n, e) = (at(0, TimeOfDay::Morning), at(0, TimeOfDay::Noon), at(0, TimeOfDay::Evening));
        let side = |l: &Lighting, plus: bool| l.lights.iter().filter(|x| (x.position[1] > 0.0) == plus).map(|x| x.dimmer).sum::<f64>();
        // Morning: from the +y side; evening: from the −y side, low; noon: both sides, strong.
        assert!(side(&m, true) > 2.0 * side(&m, false));
        assert!(side(&e, false) > 2.0 * side(&e, true));
        assert!(side(&n, true) > 1.6 && side(&n, false) > 1.6);
        let low = |l: &Lighting| l.lights.iter().filter(|x| x.position[1] < 0.0).map(|x| x.position[2]).fold(f64::INFINITY, f64::min);
        assert!(low(&e) < 1.05, "evening light height {}", low(&e));
        assert!(e.ambient < 0.05 && m.ambient > 0.13 && n.ambient > 0.1);
        // Seeded: the same day is the same; another day differs.
        assert_eq!(at(1, TimeOfDay::Noon), at(1, TimeOfDay::Noon));
        assert_ne!(at(1, TimeOfDay::Noon), at(2, TimeOfDay::Noon));
        assert_eq!(at(1, TimeOfDay::Installed), base);
    }
}
