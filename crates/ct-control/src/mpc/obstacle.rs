//! Oriented boxes to keep out of, and the convex stand-in the MPC uses for "outside a box":
//! the half-space beyond one face. The choice of face and its failure modes are described in
//! the `mpc` module's documentation.

use ct_types::{Iso3, UnitQuat, Vec3, na};

use crate::error::ControlError;

/// One of a box's six faces, by its outward normal in the box frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BoxFace {
    /// +x.
    PlusX,
    /// −x.
    MinusX,
    /// +y.
    PlusY,
    /// −y.
    MinusY,
    /// +z (the top of a belt).
    PlusZ,
    /// −z.
    MinusZ,
}

impl BoxFace {
    /// All faces, in a fixed order.
    pub const ALL: [BoxFace; 6] = [
        BoxFace::PlusX,
        BoxFace::MinusX,
        BoxFace::PlusY,
        BoxFace::MinusY,
        BoxFace::PlusZ,
        BoxFace::MinusZ,
    ];

    /// Axis index (0 = x) and sign.
    pub fn axis_sign(self) -> (usize, f64) {
        match self {
            BoxFace::PlusX => (0, 1.0),
            BoxFace::MinusX => (0, -1.0),
            BoxFace::PlusY => (1, 1.0),
            BoxFace::MinusY => (1, -1.0),
            BoxFace::PlusZ => (2, 1.0),
            BoxFace::MinusZ => (2, -1.0),
        }
    }
}

/// An oriented box in the robot's base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxObstacle {
    /// Pose of the box's centre and axes.
    pub base_from_box: Iso3,
    /// Half edge lengths along the box's axes, metres.
    pub half_extents: Vec3,
}

impl BoxObstacle {
    /// A box centred at `centre`, turned by `rotation`, with `half_extents` (all > 0).
    pub fn new(centre: Vec3, rotation: UnitQuat, half_extents: Vec3) -> Result<Self, ControlError> {
        if !centre
            .iter()
            .chain(rotation.coords.iter())
            .all(|v| v.is_finite())
        {
            return Err(ControlError::NotFinite("obstacle pose"));
        }
        if !half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(ControlError::Model(format!(
                "obstacle half extents {half_extents:?} must be finite and positive"
            )));
        }
        Ok(Self {
            base_from_box: Iso3::from_parts(na::Translation3::from(centre), rotation),
            half_extents,
        })
    }

    /// An axis-aligned box from its lower and upper corners.
    pub fn from_corners(lower: Vec3, upper: Vec3) -> Result<Self, ControlError> {
        Self::new(
            (lower + upper) / 2.0,
            UnitQuat::identity(),
            (upper - lower) / 2.0,
        )
    }

    /// The box grown by `margin` on every side.
    pub fn inflated(&self, margin: f64) -> Self {
        Self {
            base_from_box: self.base_from_box,
            half_extents: self.half_extents.add_scalar(margin),
        }
    }

    /// `p` (base frame) in the box frame.
    fn local(&self, p: &Vec3) -> Vec3 {
        self.base_from_box
            .inverse_transform_point(&na::Point3::from(*p))
            .coords
    }

    /// How far `p` is beyond each face's plane (negative: on the inner side), in
    /// [`BoxFace::ALL`] order.
    pub fn face_distances(&self, p: &Vec3) -> [f64; 6] {
        let l = self.local(p);
        BoxFace::ALL.map(|f| {
            let (a, s) = f.axis_sign();
            s * l[a] - self.half_extents[a]
        })
    }

    /// The face whose plane `p` is farthest beyond, and that distance (negative inside).
    pub fn best_face(&self, p: &Vec3) -> (BoxFace, f64) {
        let d = self.face_distances(p);
        let mut best = (BoxFace::ALL[0], d[0]);
        for (f, v) in BoxFace::ALL.iter().zip(d).skip(1) {
            if v > best.1 {
                best = (*f, v);
            }
        }
        best
    }

    /// Euclidean signed distance from `p` to the box surface (negative inside: minus the
    /// depth to the nearest face).
    pub fn signed_distance(&self, p: &Vec3) -> f64 {
        let l = self.local(p);
        let q = l.abs() - self.half_extents;
        let outside = q.map(|v| v.max(0.0)).norm();
        outside + q.max().min(0.0)
    }

    /// The half-space beyond `face`: `(n, b)` with outward unit normal `n` (base frame) such
    /// that the face's plane is `n·x = b`.
    pub fn face_plane(&self, face: BoxFace) -> (Vec3, f64) {
        let (a, s) = face.axis_sign();
        let mut local_n = Vec3::zeros();
        local_n[a] = s;
        let n = self.base_from_box.rotation * local_n;
        let b = n.dot(&self.base_from_box.translation.vector) + self.half_extents[a];
        (n, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_and_faces_of_a_turned_box() {
        let rot = UnitQuat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
        let b = BoxObstacle::new(
            Vec3::new(0.55, 0.0, 0.425),
            rot,
            Vec3::new(0.8, 0.15, 0.425),
        )
        .expect("box");
        // Above the top: +z face, 0.1 m.
        let p = Vec3::new(0.55, 0.3, 0.95);
        assert_eq!(b.best_face(&p).0, BoxFace::PlusZ);
        assert!((b.signed_distance(&p) - 0.1).abs() < 1e-12);
        // In front (world −x is the box's +y after the quarter turn), 5 cm out.
        let p = Vec3::new(0.35, 0.0, 0.5);
        assert_eq!(b.best_face(&p), (BoxFace::PlusY, b.face_distances(&p)[2]));
        assert!((b.signed_distance(&p) - 0.05).abs() < 1e-12);
        let (n, off) = b.face_plane(BoxFace::PlusY);
        assert!(
            (n - Vec3::new(-1.0, 0.0, 0.0)).norm() < 1e-12
                && (n.dot(&p) - off - 0.05).abs() < 1e-12
        );
        // Off a corner the Euclidean distance exceeds every face distance.
        let p = Vec3::new(0.8, 0.9, 0.95);
        assert!(b.signed_distance(&p) > b.best_face(&p).1 + 1e-3);
        // Inside: minus the depth to the nearest face.
        let p = Vec3::new(0.55, 0.0, 0.80);
        assert!(
            (b.signed_distance(&p) + 0.05).abs() < 1e-12 && b.best_face(&p).0 == BoxFace::PlusZ
        );
        assert!((b.inflated(0.05).signed_distance(&p) + 0.1).abs() < 1e-12);
    }

    #[test]
    fn bad_boxes_are_refused() {
        assert!(
            BoxObstacle::from_corners(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 1.0)).is_err()
        );
        assert!(
            BoxObstacle::new(
                Vec3::new(f64::NAN, 0.0, 0.0),
                UnitQuat::identity(),
                Vec3::repeat(0.1)
            )
            .is_err()
        );
    }
}
