//! Properties over random valid inputs: the forces are finite (no NaN anywhere, including zero
//! slip and Re from 0 to ~1e8), drag is K w with K >= 0, and lift is perpendicular to both the
//! slip and the relative spin.

use erodem::coupling::{
    fluid_forces, BuoyancyMode, DragLaw, FluidSample, ForceModels, GanserK1, LiftModel, ParticleShape, ParticleState,
    VoidageCorrection,
};
use erodem::math::{vec3, Vec3};
use proptest::prelude::*;

fn law(i: usize) -> DragLaw {
    [
        DragLaw::None,
        DragLaw::SchillerNaumann,
        DragLaw::DiFelice,
        DragLaw::HaiderLevenspiel,
        DragLaw::Ganser(GanserK1::Isometric),
        DragLaw::Ganser(GanserK1::ProjectedArea),
    ][i]
}

fn vector(scale: f64) -> impl Strategy<Value = Vec3> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(move |(x, y, z)| vec3(x, y, z) * scale)
}

proptest! {
    #[test]
    fn forces_are_finite_and_drag_and_lift_point_the_right_way(
        law_index in 0usize..6,
        lift_index in 0usize..3,
        voidage_off in any::<bool>(),
        zero_slip in any::<bool>(),
        w in vector(20.0),
        omega in vector(2000.0),
        curl in vector(1000.0),
        d_v in 1e-5..1e-2f64,
        phi in 0.3..=1.0f64,
        dn_over_dv in 0.5..2.0f64,
        alpha_f in 0.3..=1.0f64,
        rho in 1.0..2000.0f64,
        mu in 1e-5..1e-1f64,
    ) {
        let lift = [LiftModel::None, LiftModel::RubinowKeller, LiftModel::OesterleDinh][lift_index];
        let voidage = if voidage_off { VoidageCorrection::Off } else { VoidageCorrection::DiFelice };
        let models = ForceModels { drag: law(law_index), voidage, lift, buoyancy: BuoyancyMode::Explicit, ..ForceModels::default() };
        let u = vec3(1.0, -0.5, 0.2);
        let v_p = if zero_slip { u } else { u - w };
        let fluid = FluidSample { u, curl_u: curl, alpha_f, ..FluidSample::still(rho, mu) };
        let volume = std::f64::consts::PI * d_v.powi(3) / 6.0;
        let shape = ParticleShape { d_v, phi, volume, d_n: Some(dn_over_dv * d_v), ideal: None };
        let state = ParticleState { mass: 2500.0 * volume, velocity: v_p, angular_velocity: omega };
        let f = fluid_forces(&models, &fluid, &shape, &state).unwrap();
        for x in [f.drag, f.lift, f.virtual_mass, f.pressure, f.buoyancy, f.gravity, f.total] {
            prop_assert!(x.iter().all(|c| c.is_finite()), "{f:?}");
        }
        prop_assert!(f.drag_coefficient.is_finite() && f.drag_coefficient >= 0.0);
        let slip = u - v_p;
        prop_assert!((f.drag - f.drag_coefficient * slip).norm() <= 1e-12 * f.drag.norm().max(1e-300));
        prop_assert!(f.drag.dot(&slip) >= 0.0, "drag opposes the particle's motion relative to the fluid");
        let spin = 0.5 * curl - omega;
        if f.lift.norm() > 0.0 {
            prop_assert!(f.lift.dot(&slip).abs() <= 1e-9 * f.lift.norm() * slip.norm());
            prop_assert!(f.lift.dot(&spin).abs() <= 1e-9 * f.lift.norm() * spin.norm());
        }
        if zero_slip {
            prop_assert_eq!(f.drag, Vec3::zeros());
            prop_assert_eq!(f.lift, Vec3::zeros());
        }
    }
}
