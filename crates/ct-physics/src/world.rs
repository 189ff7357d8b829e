//! [`SimWorld`]: a cell's Rapier world, built from a [`WorldSpec`] and stepped at a fixed
//! rate. It owns every Rapier set; nothing of Rapier leaves it except through the plain-data
//! [`SceneSnapshot`], joint states and contact reports.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use ct_scene::WorldSpec;
use ct_types::light::Lighting;
use ct_types::sensor::{Mount, SensorConfig};
use ct_types::snapshot::{RobotState, SensorPose};
use ct_types::{BodyClass, BodyView, Fnv64, InstanceId, Iso3, PartKind, SceneSnapshot, Visual};
use rapier3d::prelude::*;

use crate::conveyor::ConveyorHooks;
use crate::convert::{from_pose, to_array, to_pose, to_vector};
use crate::error::PhysicsError;
use crate::fixtures::{self, Fixture};
use crate::robot::RobotInstance;
use crate::servo::JointCommand;
use crate::shapes::part_shapes;
use crate::spawner::Spawner;
use crate::suction::SuctionCup;

/// Natural frequency of the contact springs, Hz (twice this against fixed bodies).
const CONTACT_NATURAL_FREQUENCY_HZ: f32 = 120.0;

/// One body the world knows by id.
#[derive(Clone, Debug)]
pub(crate) struct BodyRecord {
    pub id: InstanceId,
    pub name: String,
    pub class: BodyClass,
    pub handle: RigidBodyHandle,
    pub visuals: Arc<Vec<Visual>>,
}

/// Collider shapes and visuals of a part kind, built once per world.
#[derive(Debug)]
struct PartAssets {
    shapes: Vec<(Pose, SharedShape)>,
    density: f32,
    friction: f32,
    visuals: Arc<Vec<Visual>>,
}

/// Two bodies touching.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The body with the smaller id.
    pub a: InstanceId,
    /// The other body.
    pub b: InstanceId,
    /// Deepest penetration among the contact points, metres (0 when just touching).
    pub depth_m: f64,
    /// Smallest signed distance among the contact points, metres (negative = penetrating).
    /// Rapier keeps speculative contacts a little apart; `< ~1 mm` means touching.
    pub distance_m: f64,
    /// Sum of the normal impulses over the last step, N·s.
    pub normal_impulse: f64,
}

/// A cell's physics.
pub struct SimWorld {
    gravity: Vector,
    params: IntegrationParameters,
    pub(crate) pipeline: PhysicsPipeline,
    islands: IslandManager,
    pub(crate) broad_phase: DefaultBroadPhase,
    pub(crate) narrow_phase: NarrowPhase,
    pub(crate) bodies: RigidBodySet,
    pub(crate) colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    pub(crate) multibodies: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    pub(crate) hooks: ConveyorHooks,
    pub(crate) records: Vec<BodyRecord>,
    pub(crate) record_of_body: HashMap<RigidBodyHandle, usize>,
    pub(crate) robots: Vec<RobotInstance>,
    pub(crate) suction: Vec<SuctionCup>,
    /// The first non-finite state Rapier quarantined, kept until the world is rebuilt.
    pub(crate) divergence: Option<(Option<InstanceId>, PhysicsError)>,
    part_assets: BTreeMap<PartKind, PartAssets>,
    pub(crate) spawner: Option<Spawner>,
    pub(crate) sensors: Vec<SensorConfig>,
    lighting: Lighting,
    next_id: u32,
    steps: u64,
    dt: f64,
    seed: u64,
    pub(crate) spec: Arc<WorldSpec>,
}

impl std::fmt::Debug for SimWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimWorld").field("world", &self.spec.name).field("bodies", &self.records.len()).field("time_s", &self.time_s()).finish()
    }
}

impl SimWorld {
    /// Builds the world of `spec` for a run seeded with `seed`: fixtures, robots at their
    /// initial joint positions, placed parts, and the heap's parts at their (seeded) drop
    /// poses. Call [`Self::settle`] to let a heap come to rest.
    pub fn build(spec: Arc<WorldSpec>, seed: u64) -> Result<Self, PhysicsError> {
        let dt = spec.physics.timestep_s;
        let mut params = IntegrationParameters::default();
        params.dt = dt as f32;
        params.num_solver_iterations = spec.physics.solver_iterations;
        params.length_unit = spec.physics.length_unit_m as f32;
        // Stiffer contacts than Rapier's game-scale defaults (30 Hz / 60 Hz against fixed
        // bodies): a 60 g part squeezed by a gripper must not sink millimetres into its
        // fingers. Friction also acts in the position-correction pass (world setting,
        // default on), or a squeezed part is pushed out of the grip by that correction.
        params.contact_softness.natural_frequency = CONTACT_NATURAL_FREQUENCY_HZ;
        params.static_contact_softness.natural_frequency = 2.0 * CONTACT_NATURAL_FREQUENCY_HZ;
        params.friction_in_bias_pass = spec.physics.friction_in_position_correction;
        let mut world = Self {
            gravity: to_vector(spec.physics.gravity),
            params,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad_phase: DefaultBroadPhase::default(),
            narrow_phase: NarrowPhase::new(),
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibodies: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            hooks: ConveyorHooks::default(),
            records: Vec::new(),
            record_of_body: HashMap::new(),
            robots: Vec::new(),
            suction: Vec::new(),
            divergence: None,
            part_assets: BTreeMap::new(),
            spawner: None,
            sensors: spec.sensors.clone(),
            lighting: spec.lighting.clone(),
            next_id: 1,
            steps: 0,
            dt,
            seed,
            spec: spec.clone(),
        };
        if let Some(albedo) = spec.floor_albedo {
            world.add_fixture(&fixtures::floor(albedo));
        }
        for t in &spec.tables {
            world.add_fixture(&fixtures::table(t));
        }
        for b in &spec.bins {
            world.add_fixture(&fixtures::bin(b));
        }
        for c in &spec.conveyors {
            let handles = world.add_fixture(&fixtures::conveyor(c));
            let direction = c.world_from_belt.rotation * ct_types::Vec3::x();
            world.hooks.add_belt(handles[0], to_vector((direction * c.belt_speed_mps).into()));
            if let Some(collider) = world.colliders.get_mut(handles[0]) {
                collider.set_active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
            }
        }
        for r in &spec.robots {
            let robot = RobotInstance::insert(r, dt, &mut world.bodies, &mut world.colliders, &mut world.multibodies)?;
            for (l, link) in robot.model.links.iter().enumerate() {
                if let Some(handle) = robot.link_bodies[l] {
                    let visuals = Arc::new(link.visuals.clone());
                    world.register(format!("{}/{}", r.name, link.name), BodyClass::RobotLink { robot: r.name.clone(), link: link.name.clone() }, handle, visuals);
                }
            }
            if let Some(s) = &r.suction {
                world.suction.push(SuctionCup::new(world.robots.len(), s.clone(), &robot.link_bodies, &r.name)?);
            }
            world.robots.push(robot);
        }
        for p in &spec.parts {
            world.add_part(p.kind, &p.world_from_part, &p.name)?;
        }
        if let Some(heap) = &spec.heap {
            crate::heap::drop_heap(&mut world, heap)?;
        }
        if let Some(s) = &spec.spawner {
            world.spawner = Some(Spawner::new(s, seed));
        }
        world.check_start_overlaps()?;
        Ok(world)
    }

    fn register(&mut self, name: String, class: BodyClass, handle: RigidBodyHandle, visuals: Arc<Vec<Visual>>) -> InstanceId {
        let id = InstanceId(self.next_id);
        self.next_id += 1;
        self.record_of_body.insert(handle, self.records.len());
        self.records.push(BodyRecord { id, name, class, handle, visuals });
        id
    }

    fn add_fixture(&mut self, f: &Fixture) -> Vec<ColliderHandle> {
        let inserted = f.insert(&mut self.bodies, &mut self.colliders);
        self.register(f.name.clone(), BodyClass::Fixture { fixture: f.kind.to_string() }, inserted.body, inserted.visuals);
        inserted.colliders
    }

    fn assets(&mut self, kind: PartKind) -> Result<&PartAssets, PhysicsError> {
        if !self.part_assets.contains_key(&kind) {
            let model = crate::tolerance::toleranced(kind.model(), self.spec.part_scale, self.spec.part_albedo_scale);
            let shapes = part_shapes(&model).map_err(|message| PhysicsError::Shape { body: kind.to_string(), message })?;
            let volume: f32 = shapes.iter().map(|(_, s)| s.mass_properties(1.0).mass()).sum();
            let visuals = Arc::new(vec![Visual { body_from_shape: Iso3::identity(), shape: ct_types::Shape::Mesh(Arc::new(model.mesh.clone())), material: model.material }]);
            self.part_assets.insert(kind, PartAssets { shapes, density: model.mass_kg as f32 / volume.max(1e-12), friction: model.friction as f32, visuals });
        }
        self.part_assets.get(&kind).ok_or_else(|| PhysicsError::Shape { body: kind.to_string(), message: "no assets".into() })
    }

    /// Adds a part at `world_from_part`; returns its instance id.
    pub fn add_part(&mut self, kind: PartKind, world_from_part: &Iso3, name: &str) -> Result<InstanceId, PhysicsError> {
        let assets = self.assets(kind)?;
        let (shapes, density, friction, visuals) = (assets.shapes.clone(), assets.density, assets.friction, assets.visuals.clone());
        // Sleeping bodies get no contact updates, so nothing may sleep on a moving belt.
        let can_sleep = self.hooks.is_empty();
        let body = self.bodies.insert(RigidBodyBuilder::dynamic().pose(to_pose(world_from_part)).can_sleep(can_sleep).build());
        for (offset, shape) in shapes {
            let c = ColliderBuilder::new(shape).position(offset).density(density).friction(friction).active_events(ActiveEvents::COLLISION_EVENTS).build();
            self.colliders.insert_with_parent(c, body, &mut self.bodies);
        }
        Ok(self.register(name.to_string(), BodyClass::Part { kind }, body, visuals))
    }

    /// Adds a fixed convex obstacle: the convex hull of `points` (world frame), named `name`,
    /// of fixture kind `"obstacle"`. For a cell's model of what it perceived (an object seen
    /// but not identified), in a world that is queried, not stepped; no visual.
    pub fn add_obstacle(&mut self, name: &str, points: &[[f64; 3]]) -> Result<InstanceId, PhysicsError> {
        let pts: Vec<Vector> = points.iter().map(|p| Vector::new(p[0] as f32, p[1] as f32, p[2] as f32)).collect();
        let collider = ColliderBuilder::convex_hull(&pts).ok_or_else(|| PhysicsError::Shape { body: name.to_string(), message: format!("no convex hull of its {} points (flat or degenerate)", pts.len()) })?.build();
        let body = self.bodies.insert(RigidBodyBuilder::fixed().build());
        self.colliders.insert_with_parent(collider, body, &mut self.bodies);
        Ok(self.register(name.to_string(), BodyClass::Fixture { fixture: "obstacle".into() }, body, Arc::new(Vec::new())))
    }

    /// Removes the body with id `id` (parts and obstacles only; fixtures and robot links stay).
    pub fn remove_part(&mut self, id: InstanceId) -> bool {
        let removable = |c: &BodyClass| matches!(c, BodyClass::Part { .. }) || matches!(c, BodyClass::Fixture { fixture } if fixture == "obstacle");
        let Some(i) = self.records.iter().position(|r| r.id == id && removable(&r.class)) else { return false };
        let record = self.records.remove(i);
        self.bodies.remove(record.handle, &mut self.islands, &mut self.colliders, &mut self.impulse_joints, &mut self.multibodies, &mut self.soft_bodies, true);
        self.record_of_body = self.records.iter().enumerate().map(|(k, r)| (r.handle, k)).collect();
        true
    }

    /// Moves part `id` to `world_from_part`, at rest.
    pub fn place_part(&mut self, id: InstanceId, world_from_part: &Iso3) -> bool {
        let Some(r) = self.records.iter().find(|r| r.id == id && matches!(r.class, BodyClass::Part { .. })) else { return false };
        if let Some(rb) = self.bodies.get_mut(r.handle) {
            rb.set_position(to_pose(world_from_part), true);
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
        }
        true
    }

    /// Advances the world by one time step: spawns, drives the joints, tests the suction
    /// cups' seals and applies their vacuum forces, then steps Rapier. A body whose state
    /// went non-finite is reported by [`Self::check_finite`], and the world no longer moves.
    pub fn step(&mut self) {
        if self.halted() {
            // Rapier's multibody solver panics on a non-finite joint state: a diverged world
            // stays frozen where it diverged (time still advances, so loops end).
            self.steps += 1;
            return;
        }
        if let Some(mut spawner) = self.spawner.take() {
            spawner.update(self);
            self.spawner = Some(spawner);
        }
        for robot in &mut self.robots {
            robot.drive(self.dt, &mut self.multibodies);
        }
        self.update_suction();
        self.pipeline.step(
            self.gravity,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibodies,
            &mut self.soft_bodies,
            &mut self.ccd,
            &self.hooks,
            &(),
        );
        self.steps += 1;
        self.note_quarantine();
    }

    /// Steps for `seconds` of simulated time (rounded to whole steps).
    pub fn step_for(&mut self, seconds: f64) {
        let n = (seconds / self.dt).round() as u64;
        for _ in 0..n {
            self.step();
        }
    }

    /// Simulated time since the world was built, seconds.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// The time step, seconds.
    pub fn timestep_s(&self) -> f64 {
        self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The seed this run was built with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The world's description.
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    /// Lights as they are now.
    pub fn lighting(&self) -> &Lighting {
        &self.lighting
    }

    /// Replaces the lighting (the KR16 cell's dimmers, times of day).
    pub fn set_lighting(&mut self, lighting: Lighting) {
        self.lighting = lighting;
    }

    /// The robot named `name`.
    pub fn robot(&self, name: &str) -> Result<&RobotInstance, PhysicsError> {
        self.robots.iter().find(|r| r.name == name).ok_or_else(|| PhysicsError::UnknownRobot(name.to_string()))
    }

    fn robot_index(&self, name: &str) -> Result<usize, PhysicsError> {
        self.robots.iter().position(|r| r.name == name).ok_or_else(|| PhysicsError::UnknownRobot(name.to_string()))
    }

    /// Measured joint positions and velocities of robot `name`, one per URDF joint.
    pub fn joint_state(&self, name: &str) -> Result<(Vec<f64>, Vec<f64>), PhysicsError> {
        Ok(self.robot(name)?.joint_state(&self.multibodies))
    }

    /// Commands joint `joint` of robot `robot`.
    pub fn command_joint(&mut self, robot: &str, joint: &str, command: JointCommand) -> Result<(), PhysicsError> {
        let r = self.robot_index(robot)?;
        let j = self.robots[r].model.joint_index(joint).ok_or_else(|| PhysicsError::Joint { robot: robot.to_string(), message: format!("no joint named {joint:?}") })?;
        self.robots[r].command(j, command)
    }

    /// Commands every actuated joint of robot `robot` to a position (one per URDF joint;
    /// fixed and mimic entries are ignored).
    pub fn command_positions(&mut self, robot: &str, positions: &[f64]) -> Result<(), PhysicsError> {
        let r = self.robot_index(robot)?;
        let model = self.robots[r].model.clone();
        if positions.len() != model.joints.len() {
            return Err(PhysicsError::Joint { robot: robot.to_string(), message: format!("expected {} joint positions, got {}", model.joints.len(), positions.len()) });
        }
        for j in model.actuated_joints() {
            self.robots[r].command(j, JointCommand::Position(positions[j]))?;
        }
        Ok(())
    }

    /// Teleports robot `robot` to `positions` (one per URDF joint), at rest.
    pub fn set_robot_positions(&mut self, robot: &str, positions: &[f64]) -> Result<(), PhysicsError> {
        let r = self.robot_index(robot)?;
        self.robots[r].set_positions(positions, &mut self.bodies, &mut self.multibodies);
        Ok(())
    }

    /// World pose of every URDF link of robot `robot`.
    pub fn link_poses(&self, robot: &str) -> Result<Vec<Iso3>, PhysicsError> {
        Ok(self.robot(robot)?.link_poses(&self.multibodies))
    }

    /// Parts in the world: `(id, kind, pose, linear speed m/s)`, in id order.
    pub fn parts(&self) -> Vec<(InstanceId, PartKind, Iso3, f64)> {
        self.records
            .iter()
            .filter_map(|r| match r.class {
                BodyClass::Part { kind } => {
                    let rb = self.bodies.get(r.handle)?;
                    Some((r.id, kind, from_pose(rb.position()), f64::from(rb.linvel().length())))
                }
                _ => None,
            })
            .collect()
    }

    /// Linear and angular speed of body `id`.
    pub fn body_speed(&self, id: InstanceId) -> Option<(f64, f64)> {
        let r = self.records.iter().find(|r| r.id == id)?;
        let rb = self.bodies.get(r.handle)?;
        Some((f64::from(rb.linvel().length()), f64::from(rb.angvel().length())))
    }

    /// Pairs of bodies in contact now, sorted.
    pub fn contacts(&self) -> Vec<Contact> {
        let mut out: BTreeMap<(InstanceId, InstanceId), (f64, f64, f64)> = BTreeMap::new();
        for pair in self.narrow_phase.contact_pairs() {
            if !pair.has_any_active_contact() {
                continue;
            }
            let body = |c: ColliderHandle| self.colliders.get(c).and_then(|c| c.parent()).and_then(|b| self.record_of_body.get(&b)).map(|&i| self.records[i].id);
            let (Some(a), Some(b)) = (body(pair.collider1), body(pair.collider2)) else { continue };
            let points = || pair.manifolds().iter().flat_map(|m| m.points.iter());
            let distance = points().map(|p| f64::from(p.dist)).fold(f64::INFINITY, f64::min);
            let impulse: f64 = points().map(|p| f64::from(p.data.impulse)).sum();
            let key = if a < b { (a, b) } else { (b, a) };
            let e = out.entry(key).or_insert((f64::INFINITY, 0.0, 0.0));
            e.0 = e.0.min(distance);
            e.1 += impulse;
        }
        out.into_iter()
            .map(|((a, b), (distance_m, normal_impulse, _))| Contact { a, b, depth_m: (-distance_m).max(0.0), distance_m, normal_impulse })
            .collect()
    }

    /// Name and class of body `id`.
    pub fn body_info(&self, id: InstanceId) -> Option<(&str, &BodyClass)> {
        self.records.iter().find(|r| r.id == id).map(|r| (r.name.as_str(), &r.class))
    }

    /// World pose of sensor `sensor` now.
    pub fn sensor_pose(&self, sensor: &SensorConfig) -> Option<Iso3> {
        match &sensor.mount {
            Mount::World => Some(sensor.mount_from_sensor),
            Mount::Link { robot, link } => {
                let r = self.robot(robot).ok()?;
                let l = r.model.link_index(link)?;
                Some(r.link_poses(&self.multibodies)[l] * sensor.mount_from_sensor)
            }
        }
    }

    /// The read-only view of the world now: every body, robot joint states, sensor poses and
    /// lights. **Ground truth.**
    pub fn snapshot(&self) -> SceneSnapshot {
        let bodies = self
            .records
            .iter()
            .filter_map(|r| {
                let rb = self.bodies.get(r.handle)?;
                Some(BodyView {
                    id: r.id,
                    name: r.name.clone(),
                    class: r.class.clone(),
                    world_from_body: from_pose(rb.position()),
                    linear_velocity: to_array(rb.linvel()),
                    angular_velocity: to_array(rb.angvel()),
                    visuals: r.visuals.clone(),
                })
            })
            .collect();
        let robots = self
            .robots
            .iter()
            .map(|r| {
                let (q, v) = r.joint_state(&self.multibodies);
                let moving: Vec<usize> = (0..r.model.joints.len()).filter(|&j| r.model.joints[j].kind.is_moving()).collect();
                RobotState {
                    robot: r.name.clone(),
                    joint_names: moving.iter().map(|&j| r.model.joints[j].name.clone()).collect(),
                    positions: moving.iter().map(|&j| q[j]).collect(),
                    velocities: moving.iter().map(|&j| v[j]).collect(),
                }
            })
            .collect();
        let sensors = self.sensors.iter().filter_map(|s| Some(SensorPose { name: s.name.clone(), world_from_sensor: self.sensor_pose(s)? })).collect();
        SceneSnapshot { time_s: self.time_s(), bodies, robots, sensors, lighting: self.lighting.clone() }
    }

    /// A digest of the exact dynamic state (every body's pose and velocity bits, every joint
    /// coordinate, every suction cup's vacuum switch): equal digests mean bit-identical worlds.
    pub fn state_digest(&self) -> u64 {
        let mut h = Fnv64::new();
        h.write_u64(self.steps);
        for r in &self.records {
            h.write_u64(u64::from(r.id.0));
            if let Some(rb) = self.bodies.get(r.handle) {
                let p = rb.position();
                for x in [p.translation.x, p.translation.y, p.translation.z, p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w] {
                    h.write_f32(x);
                }
                for v in [rb.linvel(), rb.angvel()] {
                    for x in [v.x, v.y, v.z] {
                        h.write_f32(x);
                    }
                }
            }
        }
        for robot in &self.robots {
            let (q, v) = robot.joint_state(&self.multibodies);
            for x in q.iter().chain(v.iter()) {
                h.write_f64(*x);
            }
        }
        for cup in &self.suction {
            h.write_u64(u64::from(cup.on));
        }
        h.finish()
    }
}
