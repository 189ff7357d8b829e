//! Hand-made scenes for tests, benchmarks and examples: no physics, just poses.
//!
//! [`SceneBuilder`] assembles a [`SceneSnapshot`] body by body. [`bin_scene`] is the scene of
//! the peer benchmark `pybullet_render.py`: the bin of `pybullet_bin.py` (inner 0.6 × 0.4 m,
//! walls 0.25 m high and 1 cm thick, floor top at `z = 0`) with parts of the five bin kinds
//! lying on its floor at seeded poses, and a sensor `"top"` 0.9 m above the floor looking
//! straight down (world `+y` up in the image, as PyBullet's `computeViewMatrix` with up
//! `[0, 1, 0]`).

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use ct_types::math::look_at_opencv;
use ct_types::{
    BodyClass, BodyView, InstanceId, Iso3, Light, LightKind, Lighting, Material, Mount, PartKind, Point3, SceneSnapshot, SensorConfig, SensorModel, Shape, UnitQuat, Vec3,
    Visual, stream_rng,
};
use rand::Rng;

/// Inner length of the bin along `x`, metres.
pub const BIN_X_M: f64 = 0.6;
/// Inner width of the bin along `y`, metres.
pub const BIN_Y_M: f64 = 0.4;
/// Height of the bin walls, metres.
pub const BIN_H_M: f64 = 0.25;
/// Thickness of the bin's floor and walls, metres (growing outward).
pub const BIN_WALL_M: f64 = 0.01;

/// The five part kinds of `pybullet_bin.py`, in its order.
pub const BIN_KINDS: [PartKind; 5] = [PartKind::SquarePrism, PartKind::TrianglePrism, PartKind::CrossPrism, PartKind::StarPrism, PartKind::Cube];

/// Builds a [`SceneSnapshot`] by hand.
#[derive(Clone, Debug)]
pub struct SceneBuilder {
    snapshot: SceneSnapshot,
}

impl Default for SceneBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SceneBuilder {
    /// An empty scene with no light.
    pub fn new() -> Self {
        Self { snapshot: SceneSnapshot { time_s: 0.0, bodies: Vec::new(), robots: Vec::new(), sensors: Vec::new(), lighting: Lighting::default() } }
    }

    /// Sets the uniform ambient irradiance.
    pub fn ambient(mut self, irradiance: f64) -> Self {
        self.snapshot.lighting.ambient = irradiance;
        self
    }

    /// Adds a point light.
    pub fn point_light(mut self, name: &str, position: [f64; 3], intensity: f64) -> Self {
        self.snapshot.lighting.lights.push(Light { name: name.into(), position, kind: LightKind::Point, intensity, dimmer: 1.0, shadows: true });
        self
    }

    /// Adds a light.
    pub fn light(mut self, light: Light) -> Self {
        self.snapshot.lighting.lights.push(light);
        self
    }

    /// Adds a body with the next free instance id and returns its id.
    pub fn add_body(&mut self, name: &str, class: BodyClass, world_from_body: Iso3, visuals: Arc<Vec<Visual>>) -> InstanceId {
        let id = InstanceId(self.snapshot.bodies.len() as u32 + 1);
        self.snapshot.bodies.push(BodyView { id, name: name.into(), class, world_from_body, linear_velocity: [0.0; 3], angular_velocity: [0.0; 3], visuals });
        id
    }

    /// Adds a fixture made of one box with half extents `half_extents` centred at `centre`.
    pub fn add_box(&mut self, name: &str, centre: [f64; 3], half_extents: [f64; 3], material: Material) -> InstanceId {
        let visuals = Arc::new(vec![Visual { body_from_shape: Iso3::identity(), shape: Shape::Cuboid { half_extents }, material }]);
        self.add_body(name, BodyClass::Fixture { fixture: name.into() }, Iso3::translation(centre[0], centre[1], centre[2]), visuals)
    }

    /// Adds a sensor pose.
    pub fn sensor(mut self, name: &str, world_from_sensor: Iso3) -> Self {
        self.snapshot.sensors.push(ct_types::snapshot::SensorPose { name: name.into(), world_from_sensor });
        self
    }

    /// The snapshot.
    pub fn build(self) -> SceneSnapshot {
        self.snapshot
    }
}

/// A camera at `eye` looking at `target` (OpenCV axes), world `+y` up in the image where
/// possible.
pub fn looking_at(eye: [f64; 3], target: [f64; 3]) -> Iso3 {
    look_at_opencv(Point3::from(eye), Point3::from(target), Vec3::y())
}

/// A sensor config at the world origin mount (the snapshot holds its pose).
pub fn sensor(name: &str, model: SensorModel) -> SensorConfig {
    SensorConfig { name: name.into(), mount: Mount::World, mount_from_sensor: Iso3::identity(), model }
}

/// A fronto-parallel white plate facing a camera at the origin looking along world `+z`:
/// a box 4 × 4 m, 1 cm thick, whose near face is at `z = distance_m`.
pub fn plane_facing_camera(distance_m: f64, albedo: f64) -> SceneBuilder {
    let mut b = SceneBuilder::new();
    b.add_box("plane", [0.0, 0.0, distance_m + 0.005], [2.0, 2.0, 0.005], Material::matte(albedo));
    b
}

/// The bin of `pybullet_bin.py` (floor, four walls), as one fixture of five boxes.
pub fn add_bin(b: &mut SceneBuilder) -> InstanceId {
    let (hx, hy, w, h) = (BIN_X_M / 2.0, BIN_Y_M / 2.0, BIN_WALL_M / 2.0, BIN_H_M / 2.0);
    let boxes = [
        ([0.0, 0.0, -w], [hx + BIN_WALL_M, hy + BIN_WALL_M, w]),
        ([hx + w, 0.0, h], [w, hy + BIN_WALL_M, h]),
        ([-hx - w, 0.0, h], [w, hy + BIN_WALL_M, h]),
        ([0.0, hy + w, h], [hx, w, h]),
        ([0.0, -hy - w, h], [hx, w, h]),
    ];
    let material = Material { albedo: 0.6, specular: 0.0, shininess: 20.0, display_rgb: [153, 153, 166], texture: 0.0, texture_scale_m: 0.002 };
    let visuals = boxes
        .iter()
        .map(|(c, he)| Visual { body_from_shape: Iso3::translation(c[0], c[1], c[2]), shape: Shape::Cuboid { half_extents: *he }, material })
        .collect();
    b.add_body("bin", BodyClass::Fixture { fixture: "bin".into() }, Iso3::identity(), Arc::new(visuals))
}

/// The bin with `n_parts` parts (cycling through [`BIN_KINDS`]) lying on its floor at poses
/// drawn from `stream_rng(seed, "fixtures/bin")`: random position and yaw, upside down half
/// of the time, non-overlapping where there is room and stacked on an earlier part where
/// there is not. Lit by an ambient term and one point light above; sensor `"top"` 0.9 m
/// above the floor looking down.
pub fn bin_scene(n_parts: usize, seed: u64) -> SceneSnapshot {
    let mut b = SceneBuilder::new().ambient(0.3).point_light("lamp", [0.25, -0.35, 1.4], 1.2);
    add_bin(&mut b);
    let mut rng = stream_rng(seed, "fixtures/bin");
    let mut uniform = move || f64::from(rng.next_u32()) / 4_294_967_296.0;
    let models: Vec<(PartKind, f64, f64, Arc<Vec<Visual>>)> = BIN_KINDS
        .iter()
        .map(|&k| {
            let m = k.model();
            let visuals = Arc::new(vec![Visual { body_from_shape: Iso3::identity(), shape: Shape::Mesh(Arc::new(m.mesh)), material: m.material }]);
            (k, m.footprint_m / 2.0 * 1.15, m.height_m, visuals)
        })
        .collect();
    // Placed parts: centre, bounding radius, top height.
    let mut placed: Vec<([f64; 2], f64, f64)> = Vec::new();
    for i in 0..n_parts {
        let (kind, radius, height, visuals) = &models[i % models.len()];
        let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
        let mut found = false;
        for _ in 0..200 {
            x = (uniform() - 0.5) * (BIN_X_M - 2.0 * radius);
            y = (uniform() - 0.5) * (BIN_Y_M - 2.0 * radius);
            if placed.iter().all(|(c, r, _)| (c[0] - x).hypot(c[1] - y) > r + radius) {
                found = true;
                break;
            }
        }
        if !found {
            // Stack on the part whose centre is nearest.
            if let Some((c, _, top)) = placed.iter().min_by(|a, b| (a.0[0] - x).hypot(a.0[1] - y).total_cmp(&(b.0[0] - x).hypot(b.0[1] - y))) {
                (x, y, z) = (c[0], c[1], *top);
            }
        }
        let yaw = uniform() * TAU;
        let flip = uniform() < 0.5;
        let rotation = UnitQuat::from_euler_angles(if flip { PI } else { 0.0 }, 0.0, yaw);
        let lift = if flip { *height } else { 0.0 };
        let pose = Iso3::from_parts(ct_types::na::Translation3::new(x, y, z + lift), rotation);
        placed.push(([x, y], *radius, z + height));
        b.add_body(&format!("part_{i:02}"), BodyClass::Part { kind: *kind }, pose, visuals.clone());
    }
    b.sensor("top", looking_at([0.0, 0.0, 0.9], [0.0, 0.0, 0.0])).build()
}
