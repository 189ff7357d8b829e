//! ct-vision sees images and calibration only: its normal dependencies are `ct-types` and
//! a few general-purpose crates, never a world, physics or render crate.

#[test]
fn vision_depends_on_ct_types_only() {
    let manifest = include_str!("../Cargo.toml");
    let allowed = ["ct-types", "serde", "serde_json", "thiserror", "rayon", "rand"];
    let mut section = "";
    let mut deps = Vec::new();
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line;
            continue;
        }
        if section == "[dependencies]"
            && let Some((name, _)) = line.split_once(['=', '.'])
            && !name.trim().is_empty()
        {
            deps.push(name.trim().to_string());
        }
    }
    assert!(deps.contains(&"ct-types".to_string()), "{deps:?}");
    for d in &deps {
        assert!(allowed.contains(&d.as_str()), "ct-vision -> {d} (ct-vision may depend on ct-types and {allowed:?} only)");
    }
}
