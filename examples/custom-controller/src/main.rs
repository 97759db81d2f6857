//! Plug a controller of your own into the closed loop through the `Controller` trait: here a
//! plain PD on position with a fixed level attitude target, reusing the library's minimum-norm
//! allocation. It holds a point against the restoring torque and the added mass of the true plant.

use airship_control::allocation::rotor_commands;
use airship_control::{ControlOutput, Controller, Measurement, MinNormAllocator, NominalAirship, ReferenceSample, SaturationFlags, Vec6};
use airship_math::{Mat3, Vec3, euler123_from_attitude};
use airship_plant::{AirshipModel, AirshipParams, Atmosphere};
use airship_sim::{Driver, Reference, SimConfig, initial_state, nominal_model, run};

/// Vertical PD with hover feed-forward; attitude PD towards level; no lateral control.
struct HoverPd {
    model: NominalAirship,
    alloc: MinNormAllocator,
    trim: Vec6,
}

impl Controller for HoverPd {
    fn name(&self) -> &str {
        "hover_pd"
    }
    fn update(&mut self, _t: f64, m: &Measurement, r: &ReferenceSample) -> ControlOutput {
        let ez = r.position_g.z - m.position_g.z;
        let thrust = self.model.hover_thrust_n() + self.model.mass_kg * (0.8 * ez - 2.0 * m.velocity_g.z);
        let eps = euler123_from_attitude(&m.attitude).as_vector();
        let torque = -(self.model.inertia_kg_m2 * (eps * 9.0 + m.angular_velocity_b * 6.0));
        let (w, sat) =
            rotor_commands(&self.alloc.allocate(thrust, &torque), &self.model.thrust_coeff_n_per_rad2_s2, self.model.rotor_speed_max_rad_s);
        ControlOutput {
            rotor_commands_rad_s: w,
            thrust_n: thrust,
            torque_b_nm: torque,
            attitude_command: Mat3::identity(),
            attitude_error_rad: eps,
            saturation: SaturationFlags { rotor: sat, ..Default::default() },
        }
    }
    fn reset(&mut self) {}
    fn initial_rotor_commands(&self) -> Vec6 {
        self.trim
    }
}

fn main() {
    let params = AirshipParams::paper();
    let model = nominal_model(&params, Atmosphere::NOMINAL);
    let alloc = MinNormAllocator::try_new(&model.allocation).expect("rank 4");
    let trim = rotor_commands(
        &alloc.allocate(model.hover_thrust_n(), &Vec3::zeros()),
        &model.thrust_coeff_n_per_rad2_s2,
        model.rotor_speed_max_rad_s,
    )
    .0;
    let mut driver = Driver::Controller(Box::new(HoverPd { model, alloc, trim }));
    let plant = AirshipModel::new(&params, Atmosphere::NOMINAL).expect("valid");
    let reference = Reference::Point { position_g: Vec3::new(0.0, 0.0, 2.0), heading_rad: 0.0 };
    let cfg = SimConfig::try_new(40.0, 0.001, 1, 0.01).expect("valid");
    let mut x0 = initial_state(&driver, Vec3::zeros());
    x0.angular_velocity_b = Vec3::new(0.05, -0.03, 0.0); // a gust-like kick
    let mut last = None;
    let rep = run(&plant, &mut driver, &reference, &cfg, x0, |s| last = Some(*s));
    let s = last.expect("samples");
    println!(
        "hover_pd: {:?}, z = {:.4} m (target 2 m), roll {:.4} deg, pitch {:.4} deg",
        rep.outcome,
        s.position_g.z,
        s.attitude.roll_rad.to_degrees(),
        s.attitude.pitch_rad.to_degrees()
    );
    assert!((s.position_g.z - 2.0).abs() < 0.01 && s.attitude.roll_rad.abs() < 1e-3);
}
