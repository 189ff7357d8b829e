//! Renders the frames shown in the README: one per sensor model, each in a scene like its
//! cell's, written as small composite PNGs.
//!
//! `cargo run --release -p ct-render --example doc_frames -- OUT_DIR`
//!
//! - `stereo.png`: the KR16 cell's eight workpieces on a table under four dimmable
//!   reflectors, Bumblebee2 left and right images (noisy, 8-bit), half size.
//! - `defocus.png`: bin parts 0.86 m below the DFD sensor, near- and far-focused images
//!   under the stripe projector, the central quarter of each at full resolution.
//! - `tof.png`: the Meka cell's conveyor objects seen by the SR4000: amplitude (grey),
//!   distance (0.6–1.4 m as black to white) and confidence, twice the size.

use std::path::PathBuf;
use std::sync::Arc;

use ct_render::fixtures::{self, SceneBuilder};
use ct_render::{Renderer, SensorOutput};
use ct_types::na::Translation3;
use ct_types::{
    BodyClass, DefocusConfig, GrayImage, Image, Iso3, Light, LightKind, Material, PartKind, SensorModel, Shape, StereoConfig, TofConfig, UnitQuat, Visual,
};

fn part(b: &mut SceneBuilder, kind: PartKind, xyz: [f64; 3], yaw: f64) {
    let m = kind.model();
    let visuals = Arc::new(vec![Visual { body_from_shape: Iso3::identity(), shape: Shape::Mesh(Arc::new(m.mesh)), material: m.material }]);
    let pose = Iso3::from_parts(Translation3::new(xyz[0], xyz[1], xyz[2]), UnitQuat::from_euler_angles(0.0, 0.0, yaw));
    b.add_body(kind.name(), BodyClass::Part { kind }, pose, visuals);
}

fn reflector(name: &str, position: [f64; 3], dimmer: f64) -> Light {
    Light {
        name: name.into(),
        position,
        kind: LightKind::Spot { target: [0.0, 0.0, 0.0], cone_half_angle_deg: 30.0, penumbra_deg: 12.0 },
        intensity: 1.1,
        dimmer,
        shadows: true,
    }
}

/// Half size by 2×2 averaging.
fn half(img: &GrayImage) -> GrayImage {
    Image::from_fn(img.width() / 2, img.height() / 2, |x, y| {
        let s: u32 = [(0, 0), (1, 0), (0, 1), (1, 1)].iter().map(|(dx, dy)| u32::from(*img.get(2 * x + dx, 2 * y + dy))).sum();
        ((s + 2) / 4) as u8
    })
}

/// The central half of the image (full resolution, so the stripes stay visible).
fn crop(img: &GrayImage) -> GrayImage {
    let (w, h) = (img.width() / 2, img.height() / 2);
    Image::from_fn(w, h, |x, y| *img.get(x + w / 2, y + h / 2))
}

/// Twice the size, nearest neighbour.
fn double(img: &GrayImage) -> GrayImage {
    Image::from_fn(img.width() * 2, img.height() * 2, |x, y| *img.get(x / 2, y / 2))
}

/// Images side by side with a 4-pixel white gap.
fn side_by_side(images: &[GrayImage]) -> GrayImage {
    let h = images.iter().map(Image::height).max().unwrap_or(0);
    let w = images.iter().map(Image::width).sum::<usize>() + 4 * (images.len().saturating_sub(1));
    let mut out = Image::filled(w, h, 255u8);
    let mut x0 = 0;
    for img in images {
        for y in 0..img.height() {
            for x in 0..img.width() {
                out.set(x0 + x, y, *img.get(x, y));
            }
        }
        x0 += img.width() + 4;
    }
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "crates/ct-render/doc".into()));
    std::fs::create_dir_all(&out)?;
    let mut renderer = Renderer::new();

    // KR16 cell: workpieces on a table 1 m below the stereo head, four reflectors.
    let mut b = SceneBuilder::new().ambient(0.08);
    b.add_box("table", [0.0, 0.0, -0.02], [0.6, 0.45, 0.02], Material::matte(0.35));
    for (i, kind) in PartKind::WORKPIECES.iter().enumerate() {
        let (col, row) = ((i % 4) as f64, (i / 4) as f64);
        part(&mut b, *kind, [-0.21 + 0.14 * col, 0.07 - 0.14 * row, 0.0], 0.3 * i as f64);
    }
    let mut b = b
        .light(reflector("reflector_1", [0.7, 0.6, 1.1], 1.0))
        .light(reflector("reflector_2", [-0.7, 0.6, 1.1], 0.8))
        .light(reflector("reflector_3", [-0.7, -0.6, 1.1], 0.6))
        .light(reflector("reflector_4", [0.7, -0.6, 1.1], 0.9));
    b = b.sensor("bumblebee2", fixtures::looking_at([-0.06, -0.1, 0.5], [-0.06, 0.0, 0.0]));
    let frame = renderer.render_sensor(&b.build(), &fixtures::sensor("bumblebee2", SensorModel::Stereo(StereoConfig::default())), 1, 0)?;
    if let SensorOutput::Stereo(pair) = &frame.output {
        write(&out.join("stereo.png"), &side_by_side(&[half(&pair.left), half(&pair.right)]))?;
    }

    // Bin-picking cell: the DFD sensor 0.86 m above the bin floor.
    let mut bin = fixtures::bin_scene(20, 4);
    bin.sensors.push(ct_types::snapshot::SensorPose { name: "dfd".into(), world_from_sensor: fixtures::looking_at([0.05, -0.02, 0.86], [0.05, -0.02, 0.0]) });
    let frame = renderer.render_sensor(&bin, &fixtures::sensor("dfd", SensorModel::Defocus(DefocusConfig::default())), 1, 0)?;
    if let SensorOutput::Defocus(d) = &frame.output {
        write(&out.join("defocus.png"), &side_by_side(&[crop(&d.near), crop(&d.far)]))?;
    }

    // Meka cell: a belt with the target cylinder and look-alikes, the SR4000 above it.
    let mut b = SceneBuilder::new();
    b.add_box("floor", [0.0, 0.0, -0.70], [2.0, 2.0, 0.01], Material::matte(0.3));
    b.add_box("conveyor", [0.0, 0.0, -0.05], [1.0, 0.2, 0.05], Material::matte(0.15));
    for (kind, x, y) in [(PartKind::Cylinder, -0.12, 0.03), (PartKind::Block, 0.1, -0.06), (PartKind::Bottle, 0.3, 0.05), (PartKind::Cup, -0.32, -0.05)] {
        part(&mut b, kind, [x, y, 0.0], 0.4);
    }
    let snapshot = b.sensor("sr4000", fixtures::looking_at([0.0, -0.55, 0.75], [0.0, 0.0, 0.0])).build();
    let frame = renderer.render_sensor(&snapshot, &fixtures::sensor("sr4000", SensorModel::Tof(TofConfig::default())), 1, 0)?;
    if let SensorOutput::Tof(t) = &frame.output {
        let p99 = {
            let mut a: Vec<f32> = t.amplitude.as_slice().to_vec();
            a.sort_by(f32::total_cmp);
            a[a.len() * 99 / 100].max(1e-6)
        };
        let grey = t.amplitude.map(|&a| (a / p99 * 230.0).clamp(0.0, 255.0) as u8);
        let distance = t.distance.map(|&d| if d > 0.0 { ((d - 0.6) / 0.8 * 255.0).clamp(0.0, 255.0) as u8 } else { 0 });
        let confidence = t.confidence.map(|&c| (c * 255.0).round() as u8);
        write(&out.join("tof.png"), &side_by_side(&[double(&grey), double(&distance), double(&confidence)]))?;
    }
    Ok(())
}

fn write(path: &std::path::Path, img: &GrayImage) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::write(path, ct_render::export::png8(&path.display().to_string(), img)?)?;
    println!("{}", path.display());
    Ok(())
}
