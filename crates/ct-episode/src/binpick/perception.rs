//! The bin cell's perception calls: what the cell hands the vision stack (the two DFD images
//! and its models, nothing else) and the picks it draws from what comes back.

use ct_types::GrayImage;
use ct_vision_bin::pipeline::BinPipelineConfig;

/// The intensity image the edges are found in, made from the two DFD images alone.
pub(crate) fn segmentation_image(near: &GrayImage, far: &GrayImage, config: &BinPipelineConfig) -> GrayImage {
    // SEAM: replaced by the front half's function at its merge.
    let period = config.dfd.stripe_period_px.round().max(1.0) as usize;
    let (w, h) = (near.width(), near.height());
    GrayImage::from_fn(w, h, |x, y| {
        let x0 = x.saturating_sub(period / 2).min(w.saturating_sub(period));
        let mut s = 0u32;
        for k in 0..period {
            let xx = (x0 + k).min(w - 1);
            s += u32::from(*near.get(xx, y)) + u32::from(*far.get(xx, y));
        }
        (s / (2 * period as u32)) as u8
    })
}
