//! What one URDF may make the twin hold: its nesting depth, link and joint counts, and the
//! triangles of all its meshes together ([`crate::bounds`]). Checked before the URDF parser
//! sees the document, and while its meshes load.

use crate::bounds::{MAX_LINKS, MAX_ROBOT_TRIANGLES, MAX_XML_DEPTH};

/// Refuses a document nested deeper than [`MAX_XML_DEPTH`] (`urdf-rs` recurses per level:
/// 30 000 levels overflowed its stack) or with more than [`MAX_LINKS`] links or joints.
pub(super) fn check_document(doc: &roxmltree::Document) -> Result<(), String> {
    // Document order visits a parent before its children: each node's depth is its parent's
    // plus one, kept by node id (no recursion, no walk up the ancestors).
    let mut depth = vec![0usize; doc.descendants().count()];
    for n in doc.descendants() {
        let d = n.parent().map_or(0, |p| depth[p.id().get_usize()] + usize::from(n.is_element()));
        depth[n.id().get_usize()] = d;
        if d > MAX_XML_DEPTH {
            let line = doc.text_pos_at(n.range().start).row;
            return Err(format!("elements nested more than {MAX_XML_DEPTH} deep (line {line}: <{}>); a URDF nests 5 deep", n.tag_name().name()));
        }
    }
    for tag in ["link", "joint"] {
        let count = doc.root_element().children().filter(|n| n.has_tag_name(tag)).count();
        if count > MAX_LINKS {
            return Err(format!("{count} <{tag}> elements, more than the {MAX_LINKS} a robot may have"));
        }
    }
    Ok(())
}

/// The triangles of a robot's meshes so far (each `<mesh>` counts where it is named, as each
/// is loaded there), at most [`MAX_ROBOT_TRIANGLES`].
#[derive(Debug, Default)]
pub(super) struct TriangleBudget {
    used: usize,
}

impl TriangleBudget {
    /// Counts `n` more triangles; an error once the robot's total passes the limit.
    pub(super) fn add(&mut self, n: usize) -> Result<(), String> {
        self.add_within(n, MAX_ROBOT_TRIANGLES)
    }

    fn add_within(&mut self, n: usize, max: usize) -> Result<(), String> {
        self.used = self.used.saturating_add(n);
        if self.used > max {
            return Err(format!("the robot's meshes hold {} triangles with this one, more than the {max} a robot may have (simplify them)", self.used));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(depth: usize) -> String {
        format!("<robot name=\"r\"><link name=\"a\">{}{}</link></robot>", "<x>".repeat(depth), "</x>".repeat(depth))
    }

    #[test]
    fn deep_nesting_is_refused_before_the_urdf_parser() {
        // robot and link are two levels.
        let ok = nested(MAX_XML_DEPTH - 2);
        assert_eq!(check_document(&roxmltree::Document::parse(&ok).expect("xml")), Ok(()));
        // 30 000 levels overflowed the stack of `celltwin world` (found while writing the fuzz
        // targets: fuzz/README.md).
        let deep = nested(30_000);
        let msg = check_document(&roxmltree::Document::parse(&deep).expect("xml")).expect_err("deep");
        assert!(msg.contains("nested more than 64 deep (line 1: <x>)"), "{msg}");
    }

    #[test]
    fn too_many_links_or_joints_are_refused() {
        let links: String = (0..=MAX_LINKS).map(|k| format!("<link name=\"l{k}\"/>")).collect();
        let doc = format!("<robot name=\"r\">{links}</robot>");
        let msg = check_document(&roxmltree::Document::parse(&doc).expect("xml")).expect_err("links");
        assert!(msg.contains("1001 <link> elements, more than the 1000"), "{msg}");
    }

    #[test]
    fn the_triangle_budget_is_for_the_whole_robot() {
        let mut b = TriangleBudget::default();
        assert!(b.add_within(600, 1000).is_ok());
        assert!(b.add_within(400, 1000).is_ok());
        let msg = b.add_within(1, 1000).expect_err("over");
        assert!(msg.contains("1001 triangles with this one, more than the 1000"), "{msg}");
    }
}
