//! The shapes bodies are made of, and how they look.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::math::Iso3;
use crate::mesh::TriMesh;

/// A solid in its own frame. Primitives follow the URDF conventions (cylinders along `z`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A box centred on the origin.
    Cuboid {
        /// Half edge lengths, metres.
        half_extents: [f64; 3],
    },
    /// A cylinder about `z`, centred on the origin.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Half of the length along `z`, metres.
        half_length: f64,
    },
    /// A sphere centred on the origin.
    Sphere {
        /// Radius, metres.
        radius: f64,
    },
    /// A capsule about `z`: the segment `±half_length` swept by `radius`.
    Capsule {
        /// Radius, metres.
        radius: f64,
        /// Half length of the core segment, metres.
        half_length: f64,
    },
    /// A triangle mesh (shared, so snapshots stay cheap to copy).
    Mesh(Arc<TriMesh>),
}

impl Shape {
    /// A triangle mesh of this shape, tessellated finely enough for 640×480 renders of
    /// objects a few centimetres across.
    pub fn to_trimesh(&self) -> Arc<TriMesh> {
        match self {
            Shape::Cuboid { half_extents } => Arc::new(TriMesh::cuboid(*half_extents)),
            Shape::Cylinder { radius, half_length } => Arc::new(TriMesh::cylinder(*radius, *half_length, 48)),
            Shape::Sphere { radius } => Arc::new(TriMesh::sphere(*radius, 17, 32)),
            Shape::Capsule { radius, half_length } => Arc::new(TriMesh::capsule(*radius, *half_length, 17, 32)),
            Shape::Mesh(m) => m.clone(),
        }
    }
}

/// Surface reflectance, as the grey-level sensors of the three cells see it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Diffuse (Lambertian) albedo in `[0, 1]`, at the sensors' wavelengths.
    pub albedo: f64,
    /// Specular reflectance in `[0, 1]` (Blinn–Phong), `0` for matte surfaces.
    #[serde(default)]
    pub specular: f64,
    /// Blinn–Phong exponent.
    #[serde(default = "default_shininess")]
    pub shininess: f64,
    /// Colour for display only (Rerun), sRGB.
    #[serde(default = "default_rgb")]
    pub display_rgb: [u8; 3],
    /// Surface texture: the albedo varies by up to ± this fraction over the surface (wood
    /// grain, paint speckle, machining marks); `0` for a uniform surface. It is fixed to the
    /// body, so both cameras of a stereo pair see the same pattern.
    #[serde(default)]
    pub texture: f64,
    /// Feature size of the texture, metres.
    #[serde(default = "default_texture_scale")]
    pub texture_scale_m: f64,
}

fn default_texture_scale() -> f64 {
    0.002
}

fn default_shininess() -> f64 {
    20.0
}

fn default_rgb() -> [u8; 3] {
    [180, 180, 180]
}

impl Material {
    /// A matte grey material.
    pub fn matte(albedo: f64) -> Self {
        let g = (albedo.clamp(0.0, 1.0) * 255.0) as u8;
        Self { albedo, specular: 0.0, shininess: default_shininess(), display_rgb: [g, g, g], texture: 0.0, texture_scale_m: default_texture_scale() }
    }

    /// The same material with a surface texture of relative amplitude `amplitude` and
    /// feature size `scale_m`.
    pub fn with_texture(mut self, amplitude: f64, scale_m: f64) -> Self {
        self.texture = amplitude;
        self.texture_scale_m = scale_m;
        self
    }

    /// The same material with a display colour.
    pub fn with_rgb(mut self, rgb: [u8; 3]) -> Self {
        self.display_rgb = rgb;
        self
    }
}

/// One visual element of a body: a shape placed in the body frame, and its material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Visual {
    /// Pose of the shape in the body frame.
    pub body_from_shape: Iso3,
    /// The shape.
    pub shape: Shape,
    /// Its material.
    pub material: Material,
}
