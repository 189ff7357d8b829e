//! Moving a robot arm in physics, step by step, the way every cell does it: joint setpoints
//! for a kinematic chain from a trajectory, the world stepped, collisions booked, the scene
//! shown to the observer at a fixed rate, and the wall time split into physics and
//! observation.

use ct_control::Chain;
use ct_physics::{JointCommand, SimWorld};
use ct_types::InstanceId;

use crate::clock::Lap;
use crate::contacts::Collisions;
use crate::observer::Observer;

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
        if let Some(q) = q_chain {
            if q.len() != self.chain.joints.len() {
                return Err(format!("a setpoint of {} joints for a chain of {}", q.len(), self.chain.joints.len()));
            }
            for (j, &qj) in self.chain.joints.iter().zip(q) {
                self.world.command_joint(&self.robot, &j.name, JointCommand::Position(qj)).map_err(|e| e.to_string())?;
            }
        }
        self.world.step();
        // A body gone non-finite ends the episode naming it (Rapier would freeze it silently).
        self.world.check_finite().map_err(|e| format!("the physics diverged: {e}"))?;
        let grasped = self.grasped;
        let prefixes = &self.gripper_links;
        self.collisions.update(&self.world, |link, other| Some(other) == grasped && prefixes.iter().any(|p| link.starts_with(p.as_str())));
        self.physics_s += self.lap.lap();
        if self.world.steps() % self.observe_every == 0 {
            self.observe();
            self.observe_s += self.lap.lap();
        }
        Ok(())
    }

    /// Follows `sample(t)` (chain joint positions at `t` seconds from now) for `duration_s`,
    /// then holds its end for [`SETTLE_S`].
    pub fn follow(&mut self, duration_s: f64, sample: &dyn Fn(f64) -> Vec<f64>) -> Result<(), String> {
        let t0 = self.world.time_s();
        let dt = self.world.timestep_s();
        loop {
            let t = self.world.time_s() - t0 + dt;
            let q = sample(t.min(duration_s));
            self.step(Some(&q))?;
            if t >= duration_s + SETTLE_S {
                return Ok(());
            }
        }
    }

    /// Steps without new arm setpoints for up to `max_s`, calling `each` after every step;
    /// stops early when it returns `true`.
    pub fn wait(&mut self, max_s: f64, mut each: impl FnMut(&SimWorld) -> bool) -> Result<(), String> {
        let t0 = self.world.time_s();
        while self.world.time_s() - t0 < max_s {
            self.step(None)?;
            if each(&self.world) {
                break;
            }
        }
        Ok(())
    }
}
