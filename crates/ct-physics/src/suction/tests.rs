use ct_types::{InstanceId, Iso3, Vec3};

use super::Seal;
use crate::test_worlds::{TABLE_TOP, gantry_q, gantry_world};
use crate::world::SimWorld;

fn part_pose(w: &SimWorld, id: InstanceId) -> Iso3 {
    w.parts()
        .into_iter()
        .find(|p| p.0 == id)
        .map(|p| p.2)
        .expect("the part is still in the world")
}

fn cup_pose(w: &SimWorld) -> Iso3 {
    let r = w.robot("gantry").expect("gantry");
    let l = r.model.link_index("suction_cup").expect("cup link");
    w.link_poses("gantry").expect("gantry")[l]
}

fn part_id(w: &SimWorld, name: &str) -> InstanceId {
    w.snapshot()
        .bodies
        .iter()
        .find(|b| b.name == name)
        .map(|b| b.id)
        .expect("part")
}

/// Puts the cup face at `(x, y, z)` at rest and holds it there.
fn park(w: &mut SimWorld, x: f64, y: f64, z: f64) {
    let q = gantry_q(x, y, z);
    w.set_robot_positions("gantry", &q).expect("teleport");
    w.command_positions("gantry", &q).expect("hold");
}

/// Steps `seconds`, returning the seal verdict of every step.
fn run(w: &mut SimWorld, seconds: f64) -> Vec<Seal> {
    let n = (seconds / w.timestep_s()).round() as usize;
    (0..n)
        .map(|_| {
            w.step();
            w.suction_state("gantry").expect("cup").seal
        })
        .collect()
}

#[test]
fn a_cup_lowered_onto_a_flat_prism_seals_lifts_it_holds_it_through_half_a_g_and_drops_it_when_released()
 {
    let mut w = gantry_world(
        0.0,
        15.0,
        "[[parts]]\nname = \"p\"\nkind = \"square_prism\"\non = \"table\"\n",
    );
    let id = part_id(&w, "p");
    let top = TABLE_TOP + 0.020;
    // Start 2 cm above the part with the vacuum on: too far to seal.
    park(&mut w, 0.0, 0.0, top + 0.02);
    w.set_suction("gantry", true).expect("cup");
    let seals = run(&mut w, 0.3);
    assert!(
        seals.iter().all(|s| *s == Seal::Gap),
        "sealed from 2 cm away: {seals:?}"
    );
    let rest = part_pose(&w, id);
    assert!(
        (rest.translation.vector.z - TABLE_TOP).abs() < 1e-3,
        "the prism lies on the table: {rest:?}"
    );

    // Lower the cup to 2 mm above the top face: within the 4 mm seal distance.
    w.command_positions("gantry", &gantry_q(0.0, 0.0, top + 0.002))
        .expect("command");
    let seals = run(&mut w, 0.5);
    assert_eq!(seals.last(), Some(&Seal::Sealed), "{seals:?}");
    let s = w.suction_state("gantry").expect("cup");
    assert_eq!(s.body, Some(id));
    assert!(
        (s.force_n - 60e3 * std::f64::consts::PI * 1e-4).abs() < 1e-9,
        "{}",
        s.force_n
    );
    // Pressed against the lip, and into it by the contact's compliance under the 19 N pull
    // (about 4.3 mm: the bellows' contraction; see `suction` module docs), square to the axis.
    assert!(
        s.max_gap_m.is_some_and(|g| (-0.005..0.0).contains(&g)),
        "the prism is pulled against the lip: {s:?}"
    );
    assert!(
        s.max_tilt_deg.is_some_and(|t| t < 1.0),
        "the prism sits square on the lip: {s:?}"
    );

    // Lift 10 cm: the prism comes along, pressed against the lip.
    w.command_positions("gantry", &gantry_q(0.0, 0.0, top + 0.102))
        .expect("command");
    let seals = run(&mut w, 1.0);
    assert!(
        seals.iter().all(|s| *s == Seal::Sealed),
        "the seal broke while lifting: {seals:?}"
    );
    let lifted = part_pose(&w, id).translation.vector.z;
    assert!(
        lifted - rest.translation.vector.z > 0.099,
        "the prism rose {} m with a 0.1 m lift",
        lifted - rest.translation.vector.z
    );

    // Move 0.6 m sideways at the x axis's 6 m/s²; measure the cup's own acceleration.
    let offset =
        |w: &SimWorld| (part_pose(w, id).translation.vector - cup_pose(w).translation.vector).xy();
    let before = offset(&w);
    w.command_positions("gantry", &gantry_q(0.6, 0.0, top + 0.102))
        .expect("command");
    let dt = w.timestep_s();
    let mut xs = Vec::new();
    let mut slip: f64 = 0.0;
    for _ in 0..(1.5 / dt) as usize {
        w.step();
        let s = w.suction_state("gantry").expect("cup");
        assert!(s.sealed, "the seal broke during the lateral move: {s:?}");
        xs.push(cup_pose(&w).translation.vector.x);
        slip = slip.max((offset(&w) - before).norm());
    }
    // Acceleration averaged over 5 steps (~21 ms) to read the motion, not the servo's ripple.
    let k = 5;
    let peak = (k..xs.len() - k)
        .map(|i| ((xs[i + k] - xs[i]) - (xs[i] - xs[i - k])).abs() / (k as f64 * dt).powi(2))
        .fold(0.0, f64::max);
    assert!(
        peak >= 0.5 * 9.81,
        "the cup only accelerated at {peak:.2} m/s²"
    );
    assert!(
        (xs.last().copied().unwrap_or(0.0) - 0.6).abs() < 2e-3,
        "the gantry did not arrive: {:?}",
        xs.last()
    );
    assert!(
        slip < 2e-3,
        "the prism slid {slip} m on the lip at {peak:.1} m/s²"
    );

    // Release: the prism falls back to the table.
    w.set_suction("gantry", false).expect("cup");
    let seals = run(&mut w, 1.0);
    assert!(seals.iter().all(|s| *s == Seal::Off));
    let s = w.suction_state("gantry").expect("cup");
    assert!(!s.sealed && s.body.is_none() && s.force_n == 0.0, "{s:?}");
    let dropped = part_pose(&w, id);
    assert!(
        (dropped.translation.vector.z - TABLE_TOP).abs() < 2e-3,
        "the released prism is not back on the table: {dropped:?}"
    );
    // It lands under the cup, give or take the kick of the lip's compression springing back
    // (measured: 3 cm of sliding after the 8 cm fall).
    assert!(
        (dropped.translation.vector.xy() - ct_types::na::Vector2::new(0.6, 0.0)).norm() < 0.05,
        "{dropped:?}"
    );
    assert!(
        (dropped.rotation * Vec3::z()).z > 0.999,
        "the prism lands flat: {dropped:?}"
    );
}

/// Lowers the cup to 2 mm above `top` at `(x, y)` with the vacuum on, then lifts 10 cm;
/// returns every seal verdict and how far part `name` rose.
fn try_to_pick(w: &mut SimWorld, name: &str, x: f64, y: f64, top: f64) -> (Vec<Seal>, f64) {
    let id = part_id(w, name);
    park(w, x, y, top + 0.02);
    run(w, 0.2);
    let z0 = part_pose(w, id).translation.vector.z;
    w.set_suction("gantry", true).expect("cup");
    w.command_positions("gantry", &gantry_q(x, y, top + 0.002))
        .expect("command");
    let mut seals = run(w, 0.5);
    w.command_positions("gantry", &gantry_q(x, y, top + 0.102))
        .expect("command");
    seals.extend(run(w, 0.8));
    (seals, part_pose(w, id).translation.vector.z - z0)
}

#[test]
fn a_cup_over_a_cube_edge_or_a_cross_notch_does_not_seal_and_lifts_nothing() {
    let cube = "[[parts]]\nname = \"c\"\nkind = \"cube\"\non = \"table\"\n";
    // Centred on the cube's top face the cup picks it (the check below can fail).
    let (seals, rise) = try_to_pick(
        &mut gantry_world(0.0, 15.0, cube),
        "c",
        0.0,
        0.0,
        TABLE_TOP + 0.04,
    );
    assert!(
        seals.contains(&Seal::Sealed) && rise > 0.09,
        "the centred cup must pick the cube: rose {rise}"
    );
    // Centred on an edge of the top face: half the lip is over the side.
    let (seals, rise) = try_to_pick(
        &mut gantry_world(0.0, 15.0, cube),
        "c",
        0.02,
        0.0,
        TABLE_TOP + 0.04,
    );
    assert!(
        !seals.contains(&Seal::Sealed),
        "sealed over the cube's edge: {seals:?}"
    );
    assert!(seals.contains(&Seal::Gap));
    assert!(rise.abs() < 1e-3, "the cube moved {rise} m");

    // The cross's bars are 16 mm wide: centred at (14, 14) mm the cup is over a notch.
    let cross = "[[parts]]\nname = \"x\"\nkind = \"cross_prism\"\non = \"table\"\n";
    let (seals, rise) = try_to_pick(
        &mut gantry_world(0.0, 15.0, cross),
        "x",
        0.014,
        0.014,
        TABLE_TOP + 0.02,
    );
    assert!(
        !seals.contains(&Seal::Sealed),
        "sealed over the cross's notch: {seals:?}"
    );
    assert!(rise.abs() < 1e-3, "the cross moved {rise} m");
    // On the middle of a bar it picks the cross.
    let (seals, rise) = try_to_pick(
        &mut gantry_world(0.0, 15.0, cross),
        "x",
        0.0,
        0.0,
        TABLE_TOP + 0.02,
    );
    assert!(
        seals.contains(&Seal::Sealed) && rise > 0.09,
        "the cup on the cross's centre must pick it: rose {rise}"
    );
}

#[test]
fn a_cup_straddling_two_touching_prisms_does_not_seal() {
    // Two 50 mm prisms 0.2 mm apart; the cup over the seam, its centre 3 mm onto `a` so that
    // every lip ray finds a surface (a ray down the seam itself sees a gap).
    let parts = "[[parts]]\nname = \"a\"\nkind = \"square_prism\"\non = \"table\"\nxy_m = [-0.0251, 0.0]\n\n[[parts]]\nname = \"b\"\nkind = \"square_prism\"\non = \"table\"\nxy_m = [0.0251, 0.0]\n";
    let mut w = gantry_world(0.0, 15.0, parts);
    let (seals, rise) = try_to_pick(&mut w, "a", -0.003, 0.0, TABLE_TOP + 0.02);
    assert!(
        !seals.contains(&Seal::Sealed),
        "sealed across two parts: {seals:?}"
    );
    assert!(seals.contains(&Seal::Straddles), "{seals:?}");
    let b = part_pose(&w, part_id(&w, "b")).translation.vector.z;
    assert!(
        rise.abs() < 1e-3 && (b - TABLE_TOP).abs() < 1e-3,
        "a part moved: {rise}, b at {b}"
    );
}

#[test]
fn the_seal_angle_decides_on_a_tilted_surface() {
    // A prism on a table tilted 10°: its top is 10° off the vertical cup axis, and the lip's
    // gaps span 0.2–3.8 mm, within the seal distance. A 15° cup seals, a 5° cup does not.
    let part = "[[parts]]\nname = \"p\"\nkind = \"square_prism\"\non = \"table\"\n";
    let tilt = 10f64.to_radians();
    let (y, top) = (-0.02 * tilt.sin(), TABLE_TOP + 0.02 * tilt.cos());
    for (angle, seals) in [(15.0, true), (5.0, false)] {
        let mut w = gantry_world(10.0, angle, part);
        park(&mut w, 0.0, y, top + 0.002);
        run(&mut w, 0.2);
        w.set_suction("gantry", true).expect("cup");
        w.step();
        let s = w.suction_state("gantry").expect("cup");
        let tilt_seen = s.max_tilt_deg.expect("every ray hits the prism");
        assert!((tilt_seen - 10.0).abs() < 0.5, "{s:?}");
        assert_eq!(s.sealed, seals, "seal angle {angle}°: {s:?}");
        if !seals {
            assert_eq!(s.seal, Seal::Tilted);
        }
    }
}

#[test]
fn a_sealed_cup_pulls_the_part_and_is_pulled_back_equally() {
    let mut w = gantry_world(
        0.0,
        15.0,
        "[[parts]]\nname = \"p\"\nkind = \"square_prism\"\non = \"table\"\n",
    );
    let id = part_id(&w, "p");
    park(&mut w, 0.0, 0.0, TABLE_TOP + 0.022);
    run(&mut w, 0.2);
    w.set_suction("gantry", true).expect("cup");
    w.step();
    let s = w.suction_state("gantry").expect("cup");
    assert!(s.sealed, "{s:?}");
    let cup_body = w.suction[0].cup_body;
    let part = w
        .records
        .iter()
        .find(|r| r.id == id)
        .map(|r| r.handle)
        .expect("part");
    let on_part = w
        .bodies
        .get(part)
        .map(|rb| rb.user_force())
        .expect("part body");
    let on_cup = w
        .bodies
        .get(cup_body)
        .map(|rb| rb.user_force())
        .expect("cup body");
    // The cup points down: the part is pulled up, the cup down, by ΔP·π·r².
    let f = s.force_n as f32;
    assert!(
        (on_part - rapier3d::math::Vector::Z * f).length() < 1e-4,
        "{on_part:?}"
    );
    assert!((on_cup + on_part).length() < 1e-4, "{on_cup:?}");
    assert!(Vec3::new(0.0, 0.0, 1.0).dot(&Vec3::from(s.seal_point.expect("point"))) > TABLE_TOP);
    // Switching off clears both forces at the next step.
    w.set_suction("gantry", false).expect("cup");
    w.step();
    assert_eq!(
        w.bodies.get(part).map(|rb| rb.user_force().length()),
        Some(0.0)
    );
    assert_eq!(
        w.bodies.get(cup_body).map(|rb| rb.user_force().length()),
        Some(0.0)
    );
}

#[test]
fn a_robot_without_a_cup_says_so() {
    let mut w = gantry_world(0.0, 15.0, "");
    assert!(matches!(
        w.set_suction("nobody", true),
        Err(crate::PhysicsError::UnknownRobot(_))
    ));
    w.suction.clear();
    assert!(matches!(
        w.suction_state("gantry"),
        Err(crate::PhysicsError::NoSuction(_))
    ));
}

#[test]
fn a_pick_is_a_function_of_the_world_and_its_seed() {
    let run = || {
        let parts = "[[parts]]\nname = \"p\"\nkind = \"star_prism\"\non = \"table\"\n";
        let mut w = gantry_world(0.0, 15.0, parts);
        let (seals, rise) = try_to_pick(&mut w, "p", 0.0, 0.0, TABLE_TOP + 0.02);
        (w.state_digest(), seals.contains(&Seal::Sealed), rise)
    };
    let (a, b) = (run(), run());
    assert!(a.1 && a.2 > 0.09, "the star is picked: {a:?}");
    assert_eq!(a.0, b.0, "two runs of the same pick differ");
}
