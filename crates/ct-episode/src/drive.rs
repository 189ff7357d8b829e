//! Moving a robot arm in physics, step by step, the way every cell does it: joint setpoints
//! for a kinematic chain from a trajectory, the world stepped, collisions booked, the scene
//! shown to the observer at a fixed rate, and the wall time split into physics and
//! observation.

use ct_control::Chain;
use ct_physics::{JointCommand, SimWorld};
use ct_types::InstanceId;

use crate::clock::Lap;
use crate::contacts::Collisions;
use crate::faults::{EncoderMonitor, FaultPlan};
use crate::observer::Observer;

/// How the tool holds a part, for the grip watch and the grip faults.
#[derive(Clone, Debug, PartialEq)]
pub enum Grip {
    /// Jaws: the finger joint `joint` (index in the robot's joints, named `name`) closed to
    /// `closed_at`, pushing with `effort` at `velocity`; the grip is lost when the finger
    /// closes `tolerance` beyond that (the part is no longer between the jaws).
    Jaws {
        /// Index of the finger joint in the robot's joint readings.
        joint: usize,
        /// Its name.
        name: String,
        /// Where it stopped on the part.
        closed_at: f64,
        /// Closing speed of the push.
        velocity: f64,
        /// Push force.
        effort: f64,
        /// Further closing that means the part is gone.
        tolerance: f64,
    },
    /// A vacuum cup: the grip is lost when it no longer seals on `body`.
    Vacuum {
        /// The held part.
        body: InstanceId,
    },
}

/// Scene snapshots shown to the observer per simulated second.
pub const OBSERVE_HZ: f64 = 30.0;

/// Extra time a trajectory is held at its end so the servos settle, seconds.
pub const SETTLE_S: f64 = 0.15;

/// A world and the robot arm an episode drives in it.
pub struct Drive<'o> {
    /// The world.
    pub world: SimWorld,
    /// The robot's name.
    pub robot: String,
    /// The chain whose joints the drive commands.
    pub chain: Chain,
    /// Index of the tool link in the robot's links.
    tcp_link: usize,
    observe_every: u64,
    /// Collision events so far.
    pub collisions: Collisions,
    /// The part the gripper holds or is closing on (its contacts with gripper links are the
    /// grasp, not collisions).
    pub grasped: Option<InstanceId>,
    /// Name prefixes of the gripper's links.
    gripper_links: Vec<String>,
    /// The episode's faults (none unless a batch runs under a fault set).
    pub faults: FaultPlan,
    /// The grip the tool holds its part with, watched every step (`None`: nothing held).
    pub grip: Option<Grip>,
    /// Where the grip was found lost (simulated time, what was seen): a detected drop.
    pub grip_lost: Option<(f64, String)>,
    /// Why the drive stopped the arm where it was (an implausible encoder reading, a lost
    /// grip): once set, moves and waits return at once.
    pub stopped: Option<String>,
    /// Whether the stop is the grip watch's (a cell may clear it and go on).
    stopped_by_grip: bool,
    encoders: EncoderMonitor,
    /// Wall seconds in physics steps and in observer hooks.
    pub physics_s: f64,
    /// Wall seconds in observer hooks while driving.
    pub observe_s: f64,
    lap: Lap,
    observer: &'o mut dyn Observer,
}

impl std::fmt::Debug for Drive<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Drive").field("robot", &self.robot).field("time_s", &self.world.time_s()).finish()
    }
}

impl<'o> Drive<'o> {
    /// Drives `chain` of robot `robot` in `world`; `tcp_link` is the tool link's index and
    /// `gripper_links` the name prefixes of the links allowed to touch a grasped part.
    pub fn new(world: SimWorld, robot: &str, chain: Chain, tcp_link: usize, gripper_links: &[&str], lap: Lap, observer: &'o mut dyn Observer) -> Self {
        let observe_every = ((1.0 / OBSERVE_HZ) / world.timestep_s()).round().max(1.0) as u64;
        Self {
            world,
            robot: robot.to_string(),
            chain,
            tcp_link,
            observe_every,
            collisions: Collisions::new(robot),
            grasped: None,
            gripper_links: gripper_links.iter().map(|s| s.to_string()).collect(),
            faults: FaultPlan::default(),
            grip: None,
            grip_lost: None,
            stopped: None,
            stopped_by_grip: false,
            encoders: EncoderMonitor::default(),
            physics_s: 0.0,
            observe_s: 0.0,
            lap,
            observer,
        }
    }

    /// The observer, for what the episode shows between moves.
    pub fn observer(&mut self) -> &mut dyn Observer {
        self.observer
    }

    /// Wall seconds since the last lap of the episode's stopwatch (for the stage profile).
    pub fn lap(&mut self) -> f64 {
        self.lap.lap()
    }

    /// Takes a detected grip loss (when, what was seen) so the cell can go on: the grip is
    /// forgotten and, when the loss was what stopped the arm, the arm may move again. A stop
    /// with another cause (an implausible encoder reading) stays. `None`: no grip was lost.
    pub fn take_grip_loss(&mut self) -> Option<(f64, String)> {
        let lost = self.grip_lost.take()?;
        self.grip = None;
        if self.stopped_by_grip {
            self.stopped = None;
            self.stopped_by_grip = false;
        }
        Some(lost)
    }

    /// The largest encoder residual the plausibility check saw, radians.
    pub fn encoder_residual_max_rad(&self) -> f64 {
        self.encoders.max_residual_rad
    }

    /// Shows the scene and the tool now.
    pub fn observe(&mut self) {
        self.observer.time(self.world.time_s());
        let snap = self.world.snapshot();
        self.observer.scene(&snap);
        if let Ok(poses) = self.world.link_poses(&self.robot)
            && let Some(tcp) = poses.get(self.tcp_link)
        {
            self.observer.tool(tcp);
        }
    }

    /// One physics step; `q_chain` (the chain's joints) becomes the arm's setpoint when given.
    /// Other joints (the gripper) keep their commands.
    pub fn step(&mut self, q_chain: Option<&[f64]>) -> Result<(), String> {
        let t = self.world.time_s();
        let offsets = if self.faults.is_none() { None } else { self.faults.encoder_offsets(t, self.chain.joints.len()) };
        if let Some(q) = q_chain {
            if q.len() != self.chain.joints.len() {
                return Err(format!("a setpoint of {} joints for a chain of {}", q.len(), self.chain.joints.len()));
            }
            for (k, (j, &qj)) in self.chain.joints.iter().zip(q).enumerate() {
                // The controller commands in what its encoders read: a joint whose encoder
                // reads high is driven that much low.
                let qj = qj - offsets.as_ref().map_or(0.0, |o| o[k]);
                self.world.command_joint(&self.robot, &j.name, JointCommand::Position(qj)).map_err(|e| e.to_string())?;
            }
        }
        if !self.faults.is_none() {
            self.apply_grip_faults(t)?;
        }
        self.world.step();
        // A body gone non-finite ends the episode naming it (Rapier would freeze it silently).
        self.world.check_finite().map_err(|e| format!("the physics diverged: {e}"))?;
        let grasped = self.grasped;
        let prefixes = &self.gripper_links;
        self.collisions.update(&self.world, |link, other| Some(other) == grasped && prefixes.iter().any(|p| link.starts_with(p.as_str())));
        self.watch(offsets.as_deref())?;
        self.physics_s += self.lap.lap();
        if self.world.steps() % self.observe_every == 0 {
            self.observe();
            self.observe_s += self.lap.lap();
        }
        Ok(())
    }

    /// The grip faults due at `t`: the grip's force lost, the part pulled out.
    fn apply_grip_faults(&mut self, t: f64) -> Result<(), String> {
        let Some(grip) = self.grip.clone() else { return Ok(()) };
        if let Some(scale) = self.faults.grip_loss(t) {
            match &grip {
                Grip::Jaws { name, velocity, effort, .. } => {
                    self.world.command_joint(&self.robot, name, JointCommand::Push { velocity: *velocity, effort: effort * scale }).map_err(|e| e.to_string())?;
                }
                Grip::Vacuum { .. } => self.world.set_suction_force_scale(&self.robot, scale).map_err(|e| e.to_string())?,
            }
        }
        if let Some(weights) = self.faults.slip(t) {
            let held = match &grip {
                Grip::Vacuum { body } => Some(*body),
                Grip::Jaws { .. } => self.grasped,
            };
            if let Some(id) = held
                && let Some(mass) = self.world.parts().iter().find(|p| p.0 == id).map(|p| p.1.model().mass_kg * self.world.spec().part_scale.powi(3))
            {
                let dt = self.world.timestep_s();
                self.world.apply_impulse(id, [0.0, 0.0, -weights * mass * 9.81 * dt]).map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }

    /// What the controller checks after every step, whatever the faults: its encoders agree
    /// with the joints' motion, and the grip still holds. Either failing stops the arm.
    fn watch(&mut self, offsets: Option<&[f64]>) -> Result<(), String> {
        let (q_full, v_full) = self.world.joint_state(&self.robot).map_err(|e| e.to_string())?;
        let t = self.world.time_s();
        let mut q = self.chain.from_full(&q_full);
        if let Some(o) = offsets {
            for (qj, oj) in q.iter_mut().zip(o) {
                *qj += oj;
            }
        }
        let v = self.chain.from_full(&v_full);
        if let Some((j, r)) = self.encoders.check(&q, &v, self.world.timestep_s())
            && self.stopped.is_none()
        {
            self.stopped = Some(format!("joint {} ({}) read {:.2}° off its motion at {t:.2} s: an implausible encoder reading; the arm was stopped where it was", j + 1, self.chain.joints[j].name, r.to_degrees()));
        }
        if self.grip_lost.is_none() {
            let lost = match &self.grip {
                Some(Grip::Jaws { joint, closed_at, tolerance, .. }) => q_full.get(*joint).filter(|qf| **qf < closed_at - tolerance).map(|qf| format!("the jaws closed {:.1} mm past where they held the part", (closed_at - qf) * 1000.0)),
                Some(Grip::Vacuum { body }) => {
                    let s = self.world.suction_state(&self.robot).map_err(|e| e.to_string())?;
                    (s.on && s.body != Some(*body)).then(|| format!("the cup lost its seal on the part ({:?})", s.seal))
                }
                None => None,
            };
            if let Some(what) = lost {
                self.grip_lost = Some((t, what.clone()));
                if self.stopped.is_none() {
                    self.stopped = Some(format!("grip lost at {t:.2} s: {what}; the arm was stopped where it was"));
                    self.stopped_by_grip = true;
                }
            }
        }
        Ok(())
    }

    /// Follows `sample(t)` (chain joint positions at `t` seconds from now) for `duration_s`,
    /// then holds its end for [`SETTLE_S`].
    pub fn follow(&mut self, duration_s: f64, sample: &dyn Fn(f64) -> Vec<f64>) -> Result<(), String> {
        if self.stopped.is_some() {
            return Ok(());
        }
        let t0 = self.world.time_s();
        let dt = self.world.timestep_s();
        loop {
            let t = self.world.time_s() - t0 + dt;
            let q = sample(t.min(duration_s));
            self.step(Some(&q))?;
            if t >= duration_s + SETTLE_S || self.stopped.is_some() {
                return Ok(());
            }
        }
    }

    /// Steps without new arm setpoints for up to `max_s`, calling `each` after every step;
    /// stops early when it returns `true`.
    pub fn wait(&mut self, max_s: f64, mut each: impl FnMut(&SimWorld) -> bool) -> Result<(), String> {
        let t0 = self.world.time_s();
        while self.world.time_s() - t0 < max_s && self.stopped.is_none() {
            self.step(None)?;
            if each(&self.world) {
                break;
            }
        }
        Ok(())
    }
}
