//! The entry points: a [`Renderer`] that keeps tessellated meshes between frames, and the
//! free function [`render_sensor`] for one-off frames.

use std::sync::Arc;

use ct_types::{CameraIntrinsics, Image, Iso3, SceneSnapshot, SensorConfig, SensorModel};

use crate::camera::{Camera, ViewPlan, plan_view};
use crate::error::{RenderError, check_pose, check_range};
use crate::gbuffer::Keep;
use crate::gbuffer::GBuffer;
use crate::raster::{RasterOptions, Scratch};
use crate::scene::{MeshCache, PreparedScene};
use crate::sensor::{self, SensorFrame};
use crate::camera::Pinhole;
use crate::shading::{Affine, PatternProjector, Projector, ProjectorMount, Shader, ShadowOptions, StripePattern, light_shadow_maps, validate_lighting};
use crate::shadow::ShadowMap;
use crate::view::{self, View};

/// Renderer settings that are not part of any sensor's physics.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct RenderOptions {
    /// Whether lights (and posed projectors) cast shadows.
    pub shadows: bool,
    /// Texels per side of a spot light's shadow map (a point light's cube uses half this
    /// per face).
    pub shadow_map_size: u32,
    /// Near clipping distance of every camera, metres.
    pub near_m: f64,
    /// Whether [`Renderer::render_view`] keeps per-pixel normals (sensor ground truth always
    /// does).
    pub view_normals: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self { shadows: true, shadow_map_size: 1024, near_m: 0.01, view_normals: true }
    }
}

impl RenderOptions {
    /// These options without shadows.
    pub fn without_shadows(mut self) -> Self {
        self.shadows = false;
        self
    }

    /// These options without normals in plain views.
    pub fn without_view_normals(mut self) -> Self {
        self.view_normals = false;
        self
    }

    fn validate(&self) -> Result<(), RenderError> {
        check_range("options.shadow_map_size", f64::from(self.shadow_map_size), 16.0..=8192.0, "16 to 8192 texels")?;
        check_range("options.near_m", self.near_m, 1e-5..=10.0, "a near distance between 10 µm and 10 m")
    }

    pub(crate) fn raster(&self) -> RasterOptions {
        RasterOptions { cull_back_faces: true, near_m: self.near_m }
    }

    pub(crate) fn shadow(&self) -> ShadowOptions {
        ShadowOptions { enabled: self.shadows, size: self.shadow_map_size as usize, near_m: self.near_m }
    }
}

/// Plans of distorted cameras are worth keeping: each costs an undistortion per pixel.
const PLAN_CACHE_LEN: usize = 8;

/// Renders sensor frames and camera views of scene snapshots.
///
/// It keeps the tessellated meshes of the bodies it has seen (keyed by the `Arc` a running
/// world shares between snapshots) and the pixel plans of distorted cameras, so rendering
/// frame after frame of one world costs only the rendering. It is plain data: one per thread,
/// or behind a mutex. Parallelism comes from rayon's current pool; install a pool with
/// `rayon::ThreadPoolBuilder` to choose the number of threads (results do not depend on it).
#[derive(Debug, Default)]
pub struct Renderer {
    cache: MeshCache,
    options: RenderOptions,
    plans: Vec<(CameraIntrinsics, Arc<ViewPlan>)>,
    scratch: Scratch,
}

/// What the sensor models need from the renderer for one frame.
pub(crate) struct Frame<'a> {
    pub snapshot: &'a SceneSnapshot,
    pub scene: PreparedScene,
    pub options: RenderOptions,
    pub name: &'a str,
    pub seed: u64,
    pub frame_index: u64,
    plans: &'a mut Vec<(CameraIntrinsics, Arc<ViewPlan>)>,
    /// The renderer's buffers, reused from view to view.
    pub scratch: &'a mut Scratch,
}

impl Frame<'_> {
    /// The pixel plan of a camera with intrinsics `k` (validated by the caller).
    pub fn plan(&mut self, k: &CameraIntrinsics) -> Result<Arc<ViewPlan>, RenderError> {
        plan_cached(self.plans, self.name, k)
    }

    /// The noise stream name of image `image`.
    pub fn stream(&self, image: &str) -> String {
        crate::noise::stream_name(self.name, image, self.frame_index)
    }
}

fn plan_cached(plans: &mut Vec<(CameraIntrinsics, Arc<ViewPlan>)>, name: &str, k: &CameraIntrinsics) -> Result<Arc<ViewPlan>, RenderError> {
    if let Some((_, p)) = plans.iter().find(|(q, _)| q == k) {
        return Ok(p.clone());
    }
    let plan = Arc::new(plan_view(name, k)?);
    if !k.distortion.is_none() {
        if plans.len() >= PLAN_CACHE_LEN {
            plans.remove(0);
        }
        plans.push((*k, plan.clone()));
    }
    Ok(plan)
}

impl Renderer {
    /// A renderer with default options.
    pub fn new() -> Self {
        Self::default()
    }

    /// A renderer with `options`.
    pub fn with_options(options: RenderOptions) -> Self {
        Self { options, ..Self::default() }
    }

    /// Its options.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Bodies whose meshes are cached.
    pub fn cached_bodies(&self) -> usize {
        self.cache.len()
    }

    /// Renders one frame of `sensor`, posed at `snapshot.sensor_pose(&sensor.name)`, with
    /// noise drawn from the streams `"<sensor>/<image>/<frame_index>"` of `seed`.
    pub fn render_sensor(&mut self, snapshot: &SceneSnapshot, sensor: &SensorConfig, seed: u64, frame_index: u64) -> Result<SensorFrame, RenderError> {
        self.options.validate()?;
        let world_from_sensor: Iso3 = *snapshot.sensor_pose(&sensor.name).ok_or_else(|| RenderError::SensorNotInSnapshot {
            name: sensor.name.clone(),
            known: if snapshot.sensors.is_empty() { "none".to_string() } else { snapshot.sensors.iter().map(|s| format!("{:?}", s.name)).collect::<Vec<_>>().join(", ") },
        })?;
        check_pose(|| format!("sensor {:?}", sensor.name), &world_from_sensor)?;
        validate_lighting(&snapshot.lighting)?;
        let scene = self.cache.prepare(snapshot)?;
        let mut frame = Frame { snapshot, scene, options: self.options, name: &sensor.name, seed, frame_index, plans: &mut self.plans, scratch: &mut self.scratch };
        let (output, ground_truth) = match &sensor.model {
            SensorModel::Stereo(cfg) => sensor::stereo::render(&mut frame, cfg, &world_from_sensor)?,
            SensorModel::Defocus(cfg) => sensor::defocus::render(&mut frame, cfg, &world_from_sensor)?,
            SensorModel::Tof(cfg) => sensor::tof::render(&mut frame, cfg, &world_from_sensor)?,
        };
        Ok(SensorFrame { sensor: sensor.name.clone(), frame_index, seed, time_s: snapshot.time_s, output, ground_truth })
    }

    /// Renders a plain camera view lit by the snapshot's lights: depth, instance, normal
    /// (unless [`RenderOptions::view_normals`] is off) and shaded intensity, no noise. This is
    /// the renderer without a sensor model.
    pub fn render_view(&mut self, snapshot: &SceneSnapshot, camera: &Camera) -> Result<View, RenderError> {
        self.render_view_projected(snapshot, camera, None)
    }

    /// [`Renderer::render_view`] with a stripe projector adding its light (and shadows).
    pub fn render_view_projected(&mut self, snapshot: &SceneSnapshot, camera: &Camera, projector: Option<&PatternProjector>) -> Result<View, RenderError> {
        self.view(snapshot, camera, projector, GBuffer::empty())
    }

    /// [`Renderer::render_view`] into the images of an earlier view, reusing their memory: a
    /// steady loop of frames then allocates nothing.
    pub fn render_view_into(&mut self, snapshot: &SceneSnapshot, camera: &Camera, view: &mut View) -> Result<(), RenderError> {
        let recycle = GBuffer {
            width: 0,
            height: 0,
            depth: std::mem::replace(&mut view.depth, Image::filled(0, 0, 0.0)).into_vec(),
            normal: std::mem::replace(&mut view.normal, Image::filled(0, 0, [0.0; 3])).into_vec(),
            instance: std::mem::replace(&mut view.instance, Image::filled(0, 0, 0)).into_vec(),
            material: Vec::new(),
            intensity: std::mem::replace(&mut view.intensity, Image::filled(0, 0, 0.0)).into_vec(),
        };
        *view = self.view(snapshot, camera, None, recycle)?;
        Ok(())
    }

    /// Depth along `+z` and instance ids of a view of `snapshot`, without shading, normals or
    /// shadows: the cheapest pass, for silhouettes (render a snapshot holding one body to get
    /// its full silhouette, occluders left out) and occlusion tests.
    pub fn render_geometry(&mut self, snapshot: &SceneSnapshot, camera: &Camera) -> Result<(ct_types::DepthImage, Image<u32>), RenderError> {
        self.options.validate()?;
        let scene = self.cache.prepare(snapshot)?;
        let plan = plan_cached(&mut self.plans, "view", &camera.intrinsics)?;
        let keep = Keep { normal: false, material: false };
        let g = view::draw(&scene, &plan, camera, self.options.raster(), None, keep, &mut self.scratch, GBuffer::empty());
        let (w, h) = (g.width, g.height);
        Ok((view::image_of(w, h, g.depth), view::image_of(w, h, g.instance)))
    }

    fn view(&mut self, snapshot: &SceneSnapshot, camera: &Camera, projector: Option<&PatternProjector>, recycle: GBuffer) -> Result<View, RenderError> {
        self.options.validate()?;
        validate_lighting(&snapshot.lighting)?;
        let scene = self.cache.prepare(snapshot)?;
        let plan = plan_cached(&mut self.plans, "view", &camera.intrinsics)?;
        let maps = light_shadow_maps(&scene, &snapshot.lighting, self.options.shadow());
        let projector_map = match projector {
            Some(p) => {
                let k = Camera::new("projector", p.intrinsics, p.world_from_projector)?.intrinsics;
                let pattern = StripePattern::of(&p.stripes, "projector.stripes")?;
                let map = (p.shadows && self.options.shadows).then(|| ShadowMap::from_view(&scene, p.world_from_projector, Pinhole::of(&k), self.options.near_m));
                Some((p, k, pattern, map))
            }
            None => None,
        };
        let projector = projector_map.as_ref().map(|(p, k, pattern, map)| {
            let camera_from_world = camera.camera_from_world();
            let origin = camera_from_world * ct_types::Point3::from(p.world_from_projector.translation.vector);
            Projector {
                irradiance: p.stripes.irradiance as f32,
                pattern: *pattern,
                pinhole: Pinhole::of(k),
                mount: ProjectorMount::Posed {
                    projector_from_camera: Affine::of(&(p.world_from_projector.inverse() * camera.world_from_camera)),
                    position: [origin.x as f32, origin.y as f32, origin.z as f32],
                    shadow: map.as_ref(),
                },
            }
        });
        let shader = Shader::new(&snapshot.lighting, &camera.world_from_camera, &maps, &scene.materials, projector).with_textures(crate::shading::texture_frames(&scene, &camera.world_from_camera));
        let keep = Keep { normal: self.options.view_normals, material: false };
        let mut g = view::draw(&scene, &plan, camera, self.options.raster(), Some(&shader), keep, &mut self.scratch, recycle);
        let intensity = g.take_intensity();
        let (depth, instance, normal) = g.into_images();
        Ok(View { camera: *camera, depth, instance, normal, intensity })
    }
}

/// Renders one frame of `sensor` with a fresh [`Renderer`] and default options. Prefer a
/// long-lived `Renderer` when rendering many frames of one world.
pub fn render_sensor(snapshot: &SceneSnapshot, sensor: &SensorConfig, seed: u64, frame_index: u64) -> Result<SensorFrame, RenderError> {
    Renderer::new().render_sensor(snapshot, sensor, seed, frame_index)
}
