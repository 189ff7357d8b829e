//! celltwin's kinematics and motion planning, on plain data only: no Rapier type appears
//! here. It sees a robot's [`ct_scene::RobotModel`] and measured joint positions, and returns
//! joint trajectories for the physics crate's drives to follow.
//!
//! # Brief overview
//! - [`Chain`]: the serial chain between two links, forward kinematics and the geometric
//!   Jacobian.
//! - [`Kr16Ik`]: closed-form inverse kinematics of the KR16 (all branches, limits, nearest).
//! - [`solve_dls`]: damped least-squares IK for any chain (the Meka's 7-DoF arm), with a
//!   null-space pull toward a rest posture.
//! - [`JointTrajectory`] and [`WaypointTrajectory`]: moves within velocity and acceleration
//!   limits; [`cartesian_line`] plans a straight tool-path.
//! - [`ArmModel`]: an arm chain placed in the robot's base frame, with spheres on its links
//!   ([`ArmPoint`]) and their Jacobians.
//! - [`Tracker`]: a controller run once per control period, turning measured joints and a
//!   reference tool path into joint-velocity commands. [`MpcTracker`] is a linear
//!   time-varying MPC (clarabel QP) that keeps the arm's spheres out of [`BoxObstacle`]s;
//!   [`IkTracker`] is the obstacle-blind DLS baseline; [`make_tracker`] picks one by name.
//!
//! # Invariants
//! - Trackers never command more than their share of the URDF velocity and acceleration
//!   limits, nor move a joint past its position limits (or further past them, if it already
//!   is); an infeasible MPC problem is a [`SolveStatus`], never a panic or an error.
//! - Results depend on the inputs only (no clock, no threads).
//!
//! # Example
//! ```
//! let model = ct_scene::load_robot(&ct_scene::embedded::source(), "robots/kr16/kr16.urdf".as_ref()).expect("robot");
//! let chain = ct_control::Chain::new(&model, "base_link", "tcp").expect("chain");
//! let ik = ct_control::Kr16Ik::new(&chain).expect("a KR16");
//! let home = [0.0, -1.2, 1.4, 0.0, 1.2, 0.0];
//! let pose = chain.forward(&home);
//! let back = ik.solve_nearest(&pose, &home).expect("reachable");
//! assert!(back.iter().zip(home).all(|(a, b)| (a - b).abs() < 1e-6));
//! ```

mod arm;
mod cartesian;
mod chain;
mod error;
pub mod ik;
pub mod mpc;
mod tracker;
mod trajectory;

pub use arm::{ArmKinematics, ArmModel, ArmPoint, meka_arm_points};
pub use cartesian::{CartesianLine, cartesian_line};
pub use chain::{Chain, ChainJoint, DEFAULT_ACCELERATION_PER_VELOCITY, pose_error};
pub use error::ControlError;
pub use ik::{DlsConfig, DlsSolution, Kr16Ik, solve_dls};
pub use mpc::{BoxFace, BoxObstacle, MpcConfig, MpcTracker};
pub use tracker::{ConstraintFace, IkTracker, IkTrackerConfig, SolveStatus, Tracker, TrackerKind, TrackerStep, constant_velocity_reference, make_tracker};
pub use trajectory::{JointTrajectory, WaypointTrajectory};
