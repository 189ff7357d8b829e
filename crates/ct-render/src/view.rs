//! One camera view through the whole pipeline: setup, raster, resolve, shade.

use ct_types::{DepthImage, Image};

use crate::camera::{Camera, ViewPlan};
use crate::gbuffer::{self, GBuffer, Keep};
use crate::raster::{RasterOptions, Scratch};
use crate::scene::PreparedScene;
use crate::shading::Shader;

/// A rendered camera view: ground-truth geometry and the shaded image.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// The camera it was rendered for.
    pub camera: Camera,
    /// Depth along the camera's `+z`, metres; `0` where no surface.
    pub depth: DepthImage,
    /// Instance id of the surface in each pixel ([`ct_types::InstanceId`]`.0`); `0` where
    /// no surface.
    pub instance: Image<u32>,
    /// Unit surface normal in the camera frame (OpenCV axes); zero where no surface.
    pub normal: Image<[f32; 3]>,
    /// Shaded value `albedo · E + specular · S` (see [`crate::shading`]); a white matte
    /// surface under unit irradiance gives `1`. Zero where no surface.
    pub intensity: Image<f32>,
}

/// Draws a view: setup, raster, resolve, and shading when `shader` is given, reusing the
/// buffers of `recycle` for the outputs.
#[expect(clippy::too_many_arguments, reason = "the stages of one view, passed explicitly")]
pub(crate) fn draw(scene: &PreparedScene, plan: &ViewPlan, camera: &Camera, options: RasterOptions, shader: Option<&Shader<'_>>, keep: Keep, scratch: &mut Scratch, recycle: GBuffer) -> GBuffer {
    scratch.setup(scene, &plan.raster, &camera.camera_from_world(), options);
    gbuffer::draw(scratch, plan, &scene.materials, shader, keep, recycle)
}

/// Wraps row-major pixels known to have the right length.
pub(crate) fn image_of<T: Clone + Default>(w: usize, h: usize, data: Vec<T>) -> Image<T> {
    Image::from_vec(w, h, data).unwrap_or_else(|| Image::filled(w, h, T::default()))
}

impl GBuffer {
    /// Depth, instance and normal images.
    pub(crate) fn into_images(self) -> (DepthImage, Image<u32>, Image<[f32; 3]>) {
        let (w, h) = (self.width, self.height);
        (image_of(w, h, self.depth), image_of(w, h, self.instance), image_of(w, h, self.normal))
    }

    /// The shaded image (empty when drawn without a shader).
    pub(crate) fn take_intensity(&mut self) -> Image<f32> {
        image_of(self.width, self.height, std::mem::take(&mut self.intensity))
    }
}
