//! Joint drives: every moving joint is a servo that follows its goal through a velocity- and
//! acceleration-limited setpoint generator, with PI position control on top of Rapier's
//! implicit joint motor.
//!
//! Industrial drives interpolate commanded positions themselves; so does this one, which is
//! why a raw step command moves the joint smoothly at (just below) its velocity limit rather
//! than as fast as the motor's torque allows.

/// What a joint is told to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointCommand {
    /// Go to this position (rad or m), within the velocity and acceleration limits.
    Position(f64),
    /// Move at this velocity with at most this effort (N·m or N): a gripper closing on a part
    /// until the force limit holds it.
    Push {
        /// Velocity, rad/s or m/s.
        velocity: f64,
        /// Effort limit, N·m or N.
        effort: f64,
    },
}

/// The state and tuning of one joint's drive.
#[derive(Clone, Debug, PartialEq)]
pub struct JointServo {
    /// Largest setpoint velocity (a margin below the URDF limit).
    pub max_velocity: f64,
    /// Largest setpoint acceleration.
    pub max_acceleration: f64,
    /// Position limits.
    pub limits: (f64, f64),
    /// Motor stiffness, 1/s² (acceleration-based: the gain is scaled by the joint inertia).
    pub stiffness: f64,
    /// Motor damping, 1/s.
    pub damping: f64,
    /// Integral gain, 1/s (0 = none).
    pub integral_gain: f64,
    /// Effort limit of the motor (N·m or N), if the URDF gives one.
    pub effort: Option<f64>,
    command: JointCommand,
    setpoint: f64,
    setpoint_velocity: f64,
    integral: f64,
}

/// Fraction of the URDF velocity limit the setpoint generator uses, leaving room for the
/// tracking transient of the servo so that the measured velocity stays within the limit.
pub const VELOCITY_MARGIN: f64 = 0.95;

/// Largest integral correction, rad or m.
const INTEGRAL_CLAMP: f64 = 0.05;

impl JointServo {
    /// A drive at rest at `position`.
    pub fn new(position: f64, max_velocity: f64, max_acceleration: f64, limits: (f64, f64), gains: (f64, f64, f64), effort: Option<f64>) -> Self {
        Self {
            max_velocity,
            max_acceleration,
            limits,
            stiffness: gains.0,
            damping: gains.1,
            integral_gain: gains.2,
            effort,
            command: JointCommand::Position(position),
            setpoint: position,
            setpoint_velocity: 0.0,
            integral: 0.0,
        }
    }

    /// The current command.
    pub fn command(&self) -> JointCommand {
        self.command
    }

    /// Replaces the command; positions are clamped into the joint limits.
    pub fn set_command(&mut self, command: JointCommand) {
        self.command = match command {
            JointCommand::Position(q) => JointCommand::Position(q.clamp(self.limits.0, self.limits.1)),
            push => push,
        };
    }

    /// The setpoint the drive is tracking now.
    pub fn setpoint(&self) -> (f64, f64) {
        (self.setpoint, self.setpoint_velocity)
    }

    /// Advances the setpoint generator by `dt` towards a position command. Returns whether
    /// the setpoint has reached the goal and stopped.
    pub fn advance(&mut self, dt: f64) -> bool {
        let JointCommand::Position(goal) = self.command else { return false };
        let (p, v) = (self.setpoint, self.setpoint_velocity);
        let d = goal - p;
        if d.abs() < 1e-9 && v.abs() < 1e-9 {
            self.setpoint = goal;
            self.setpoint_velocity = 0.0;
            return true;
        }
        let a = self.max_acceleration;
        // Close enough to stop on the goal this step without braking harder than a·dt.
        if d.abs() <= v.abs() * dt + 1e-12 && v.abs() <= a * dt + 1e-12 && v * d >= 0.0 {
            self.setpoint = goal;
            self.setpoint_velocity = 0.0;
            return true;
        }
        // Fastest velocity from which the joint can still stop at the goal decelerating by
        // a·dt per step: v²/(2a) + v·dt/2 = |d|.
        let stop = a * (-dt / 2.0 + (dt * dt / 4.0 + 2.0 * d.abs() / a).sqrt());
        let v_des = d.signum() * self.max_velocity.min(stop);
        let v_new = v + (v_des - v).clamp(-a * dt, a * dt);
        self.setpoint = p + v_new * dt;
        self.setpoint_velocity = v_new;
        false
    }

    /// The motor's target position and velocity this step, given the measured position, with
    /// the integral action folded into the target.
    pub fn motor_target(&mut self, measured: f64, dt: f64) -> (f64, f64) {
        match self.command {
            JointCommand::Position(_) => {
                // Integrate only while the setpoint rests: integrating the lag of a moving
                // setpoint winds up and overshoots the velocity limit when it stops.
                if self.integral_gain > 0.0 && self.setpoint_velocity == 0.0 {
                    self.integral = (self.integral + (self.setpoint - measured) * dt * self.integral_gain).clamp(-INTEGRAL_CLAMP, INTEGRAL_CLAMP);
                }
                (self.setpoint + self.integral, self.setpoint_velocity)
            }
            JointCommand::Push { velocity, .. } => {
                // The setpoint follows the joint so that a later position command starts here.
                self.setpoint = measured;
                self.setpoint_velocity = 0.0;
                self.integral = 0.0;
                (measured, velocity)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo() -> JointServo {
        JointServo::new(0.0, 2.0, 8.0, (-3.0, 3.0), (100.0, 20.0, 0.0), None)
    }

    #[test]
    fn setpoints_respect_velocity_and_acceleration_and_arrive() {
        let mut s = servo();
        s.set_command(JointCommand::Position(1.5));
        let dt = 1.0 / 240.0;
        let mut prev_v = 0.0;
        let mut arrived_at = None;
        for k in 0..2000 {
            let done = s.advance(dt);
            let (_, v) = s.setpoint();
            assert!(v.abs() <= 2.0 + 1e-12, "velocity {v}");
            assert!((v - prev_v).abs() <= 8.0 * dt + 1e-12, "acceleration {}", (v - prev_v) / dt);
            prev_v = v;
            if done {
                arrived_at = Some(k);
                break;
            }
        }
        assert_eq!(s.setpoint(), (1.5, 0.0));
        // Trapezoid: 0.25 s up, 0.5 s cruise, 0.25 s down = 1.0 s.
        let t = arrived_at.expect("arrives") as f64 * dt;
        assert!((t - 1.0).abs() < 0.05, "{t}");
    }

    #[test]
    fn position_commands_are_clamped_into_the_limits() {
        let mut s = servo();
        s.set_command(JointCommand::Position(10.0));
        assert_eq!(s.command(), JointCommand::Position(3.0));
    }

    #[test]
    fn push_keeps_the_setpoint_on_the_joint() {
        let mut s = servo();
        s.set_command(JointCommand::Push { velocity: -0.05, effort: 30.0 });
        assert_eq!(s.motor_target(0.02, 0.01), (0.02, -0.05));
        assert_eq!(s.setpoint(), (0.02, 0.0));
    }
}
