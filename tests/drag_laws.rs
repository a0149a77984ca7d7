//! Drag laws against their published formulas, evaluated here independently (written in the
//! C_D form in which the papers print them, not the C_D Re form of the library), and against
//! independent sphere references (Brown-Lawler 2003, Stokes).

use erodem::coupling::{drag, DragLaw, DragShape, GanserK1, VoidageCorrection};
use erodem::math::vec3;

const RES: [f64; 9] = [0.1, 0.5, 2.0, 10.0, 50.0, 200.0, 999.0, 5.0e3, 5.0e4];
const PHIS: [f64; 5] = [1.0, 0.9, 0.832, 0.779, 0.734];
/// Round-off only: both sides evaluate the same formula in a different algebraic order.
const FORMULA_TOL: f64 = 1e-12;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Haider & Levenspiel (1989) as printed: 24/Re (1 + A Re^B) + C/(1 + D/Re).
fn hl_printed(re: f64, phi: f64) -> f64 {
    let a = (2.3288 - 6.4581 * phi + 2.4486 * phi.powi(2)).exp();
    let b = 0.0964 + 0.5565 * phi;
    let c = (4.905 - 13.8944 * phi + 18.4222 * phi.powi(2) - 10.2599 * phi.powi(3)).exp();
    let d = (1.4681 + 12.2584 * phi - 20.7322 * phi.powi(2) + 15.8855 * phi.powi(3)).exp();
    24.0 / re * (1.0 + a * re.powf(b)) + c / (1.0 + d / re)
}

/// Ganser (1993) Eq. 18 as printed: C_D/K2 = 24/(Re K1 K2)(1 + 0.1118 (Re K1 K2)^0.6567)
/// + 0.4305/(1 + 3305/(Re K1 K2)), K1 = (d_n/(3 d_v) + (2/3) phi^-0.5)^-1.
fn ganser_printed(re: f64, phi: f64, dn_over_dv: f64) -> f64 {
    let k1 = 1.0 / (dn_over_dv / 3.0 + 2.0 / 3.0 / phi.sqrt());
    let k2 = 10f64.powf(1.8148 * (-phi.log10()).powf(0.5743));
    let r = re * k1 * k2;
    k2 * (24.0 / r * (1.0 + 0.1118 * r.powf(0.6567)) + 0.4305 / (1.0 + 3305.0 / r))
}

/// Brown & Lawler (2003) sphere correlation, an independent fit to the standard drag curve
/// (J. Environ. Eng. 129, 222-231), Re < 2e5.
fn brown_lawler(re: f64) -> f64 {
    24.0 / re * (1.0 + 0.150 * re.powf(0.681)) + 0.407 / (1.0 + 8710.0 / re)
}

#[test]
fn haider_levenspiel_matches_its_printed_formula() {
    for &phi in &PHIS {
        for &re in &RES {
            let cd = DragLaw::HaiderLevenspiel.cd(re, phi, None).unwrap();
            assert!(rel(cd, hl_printed(re, phi)) < FORMULA_TOL, "HL Re={re} phi={phi}: {cd} vs {}", hl_printed(re, phi));
        }
    }
}

#[test]
fn ganser_matches_its_printed_formula_isometric_and_oriented() {
    for &phi in &PHIS {
        for &re in &RES {
            let iso = DragLaw::Ganser(GanserK1::Isometric).cd(re, phi, None).unwrap();
            assert!(rel(iso, ganser_printed(re, phi, 1.0)) < FORMULA_TOL, "Ganser iso Re={re} phi={phi}");
            for x in [0.693, 1.0, 1.107] {
                let law = DragLaw::Ganser(GanserK1::ProjectedArea);
                let cd = law.cd(re, phi, Some(x)).unwrap();
                assert!(rel(cd, ganser_printed(re, phi, x)) < FORMULA_TOL, "Ganser d_n/d_v={x} Re={re} phi={phi}");
            }
        }
    }
    // The oriented law needs d_n: no silent fallback to the isometric K1.
    assert!(DragLaw::Ganser(GanserK1::ProjectedArea).cd(10.0, 0.8, None).is_err());
}

#[test]
fn di_felice_and_schiller_naumann_match_their_printed_formulas() {
    for &re in &RES {
        let df = (0.63 + 4.8 / re.sqrt()).powi(2);
        assert!(rel(DragLaw::DiFelice.cd(re, 1.0, None).unwrap(), df) < FORMULA_TOL, "DiFelice Re={re}");
        let sn = if re < 1000.0 { 24.0 / re * (1.0 + 0.15 * re.powf(0.687)) } else { 0.44 };
        assert!(rel(DragLaw::SchillerNaumann.cd(re, 1.0, None).unwrap(), sn) < FORMULA_TOL, "SN Re={re}");
        assert_eq!(DragLaw::None.cd(re, 1.0, None).unwrap(), 0.0);
    }
}

#[test]
fn haider_levenspiel_at_phi_1_follows_the_standard_sphere_curve() {
    // Reference: Brown-Lawler (2003). Measured: the PHYSICS.md HL coefficients at phi = 1
    // (b1 = 0.186, b2 = 0.653, b3 = 0.437, b4 = 7185) deviate by at most 7.8 % (near Re = 40)
    // over Re 0.1..1e5. The tolerance is the correlation's own accuracy band, about 8 %
    // (PHYSICS.md; issue 15 §6). The narrower 6 % band is checked only where the two curves
    // are that close (Re < 5 and 300 < Re < 3000), as a guard on the curve's shape.
    let mut worst: (f64, f64) = (0.0, 0.0);
    for i in 0..=120 {
        let re = 10f64.powf(-1.0 + 6.0 * i as f64 / 120.0);
        let d = rel(DragLaw::HaiderLevenspiel.cd(re, 1.0, None).unwrap(), brown_lawler(re));
        if d > worst.0 {
            worst = (d, re);
        }
        assert!(d < 0.08, "HL(phi=1) vs Brown-Lawler at Re={re}: {:.2} %", 100.0 * d);
        if re < 5.0 || (300.0..3000.0).contains(&re) {
            assert!(d < 0.06, "HL(phi=1) vs Brown-Lawler at Re={re}: {:.2} % > 6 %", 100.0 * d);
        }
    }
    eprintln!("HL(phi=1) vs Brown-Lawler: max deviation {:.2} % at Re = {:.3}", 100.0 * worst.0, worst.1);
}

#[test]
fn schiller_naumann_tends_to_stokes() {
    // Stokes: C_D = 24/Re. SN's correction is 0.15 Re^0.687, so the ratio tends to 1.
    for re in [1e-2, 1e-4, 1e-6, 1e-8] {
        let ratio = DragLaw::SchillerNaumann.cd(re, 1.0, None).unwrap() / (24.0 / re);
        assert!((ratio - 1.0).abs() <= 0.15 * re.powf(0.687) * (1.0 + 1e-12), "Re={re}: ratio {ratio}");
    }
    assert!((DragLaw::SchillerNaumann.cd(1e-8, 1.0, None).unwrap() * 1e-8 / 24.0 - 1.0).abs() < 1e-5);
}

#[test]
fn drag_force_is_finite_at_zero_slip_and_tends_to_stokes_drag() {
    // Stokes drag of a sphere: F = 3 pi mu d w, so K(w -> 0) = 3 pi mu d exactly for SN at
    // alpha_f = 1, and F = 0 (not NaN) at w = 0.
    let (rho, mu, d) = (998.2, 1.003e-3, 1e-3);
    let shape = DragShape { d_v: d, phi: 1.0, dn_over_dv: None };
    let stokes_k = 3.0 * std::f64::consts::PI * mu * d;
    for law in [DragLaw::SchillerNaumann, DragLaw::HaiderLevenspiel, DragLaw::Ganser(GanserK1::Isometric), DragLaw::DiFelice] {
        for voidage in [VoidageCorrection::Off, VoidageCorrection::DiFelice] {
            let at_rest = drag(law, voidage, &shape, rho, mu, 0.7, &vec3(0.0, 0.0, 0.0)).unwrap();
            assert_eq!(at_rest.force, vec3(0.0, 0.0, 0.0), "{law}");
            assert!(at_rest.k.is_finite() && at_rest.k > 0.0, "{law}: K = {}", at_rest.k);
        }
        let at_rest = drag(law, VoidageCorrection::Off, &shape, rho, mu, 1.0, &vec3(0.0, 0.0, 0.0)).unwrap();
        // Di Felice's C_D Re tends to 4.8² = 23.04, not 24 (its Stokes limit is 4 % low).
        let expected = if law == DragLaw::DiFelice { stokes_k * 23.04 / 24.0 } else { stokes_k };
        assert!(rel(at_rest.k, expected) < 1e-12, "{law}: K(0) = {} vs {expected}", at_rest.k);
        let w = vec3(1e-9, -2e-9, 0.5e-9);
        let slow = drag(law, VoidageCorrection::Off, &shape, rho, mu, 1.0, &w).unwrap();
        // Re = 2.5e-6 here: the laws' first corrections are 0.15 Re^0.687 (SN), 0.186 Re^0.653
        // (HL), 0.112 Re^0.657 (Ganser), all < 1e-4, and 2 (0.63/4.8) sqrt(Re) = 4e-4 (Di Felice).
        assert!((slow.force - expected * w).norm() < 1e-3 * expected * w.norm(), "{law}: slow drag");
        assert!(rel(slow.k, slow.force.norm() / w.norm()) < 1e-12, "{law}: K = |F|/|w|");
    }
}

#[test]
fn drag_force_has_the_voidage_factor_and_the_printed_magnitude() {
    // F_d = (1/2) C_D rho (pi d²/4) alpha^(2-chi) |w| w with Re = rho d alpha |w|/mu
    // (PHYSICS.md), recomputed here from the printed Di Felice chi.
    let (rho, mu, d, phi, alpha) = (998.2, 1.003e-3, 1.442e-3, 0.832, 0.8);
    let w = vec3(0.05, -0.02, 0.1);
    let shape = DragShape { d_v: d, phi, dn_over_dv: None };
    let re = rho * d * alpha * w.norm() / mu;
    let chi = 3.7 - 0.65 * (-(1.5 - re.log10()).powi(2) / 2.0).exp();
    for law in [DragLaw::HaiderLevenspiel, DragLaw::Ganser(GanserK1::Isometric), DragLaw::DiFelice, DragLaw::SchillerNaumann] {
        let cd = law.cd(re, phi, None).unwrap();
        let expected = 0.5 * cd * rho * std::f64::consts::PI * d * d / 4.0 * alpha.powf(2.0 - chi) * w.norm() * w;
        let got = drag(law, VoidageCorrection::DiFelice, &shape, rho, mu, alpha, &w).unwrap();
        assert!((got.force - expected).norm() < 1e-12 * expected.norm(), "{law}: {:?} vs {:?}", got.force, expected);
        assert!(rel(got.chi.unwrap(), chi) < 1e-12);
        let off = drag(law, VoidageCorrection::Off, &shape, rho, mu, alpha, &w).unwrap();
        assert!((off.force * alpha.powf(2.0 - chi) - got.force).norm() < 1e-12 * expected.norm(), "{law}: Off removes only the factor");
    }
}

#[test]
fn names_select_laws_and_unknown_names_list_the_valid_ones() {
    for name in DragLaw::NAMES {
        let law: DragLaw = name.parse().unwrap();
        assert_eq!(law.name(), name);
    }
    assert_eq!(DragLaw::from_name("Ganser").unwrap(), DragLaw::Ganser(GanserK1::Isometric));
    let msg = DragLaw::from_name("haiderlevenspiel").unwrap_err().to_string();
    for name in DragLaw::NAMES {
        assert!(msg.contains(name), "{msg}");
    }
    assert_eq!(GanserK1::from_name("projectedArea").unwrap(), GanserK1::ProjectedArea);
    assert!(GanserK1::from_name("oriented").unwrap_err().to_string().contains("isometric, projectedArea"));
    assert_eq!(VoidageCorrection::from_name("off").unwrap(), VoidageCorrection::Off);
    assert!(VoidageCorrection::from_name("Off").unwrap_err().to_string().contains("DiFelice, off"));
    assert!(DragLaw::HaiderLevenspiel.cd(10.0, 1.2, None).is_err(), "phi > 1 is rejected");
    assert!(DragLaw::HaiderLevenspiel.cd(0.0, 1.0, None).is_err(), "C_D at Re = 0 is infinite");
    assert!(DragLaw::HaiderLevenspiel.cd_re(f64::NAN, 1.0, None).is_err());
}

/// The drag laws' powers of Re and Di Felice's voidage factor are evaluated from one shared
/// ln Re (Re^b = exp(b ln Re), log10 Re = ln Re log10 e, alpha^(2-chi) = exp((2-chi) ln alpha);
/// docs/fluid-forces.md "Cost"). Against `powf` / `log10` on a dense grid, Re 1e-6 to 1e6,
/// phi 0.5 to 1, alpha 0.3 to 1, the deviation stays at a few ulps: under 1e-14 relative
/// (measured 8.4e-16 for C_D, 7.9e-16 for the voidage factor, printed with --nocapture), far
/// inside FORMULA_TOL.
#[test]
fn shared_logarithm_stays_at_round_off_of_powf() {
    const SHARED_TOL: f64 = 1e-14;
    let (mut worst_cd, mut worst_factor) = (0.0f64, 0.0f64);
    for i in 0..=240 {
        let re = 10f64.powf(-6.0 + 12.0 * i as f64 / 240.0);
        for j in 0..=10 {
            let phi = 0.5 + 0.05 * j as f64;
            worst_cd = worst_cd.max(rel(DragLaw::HaiderLevenspiel.cd(re, phi, None).unwrap(), hl_printed(re, phi)));
            worst_cd = worst_cd.max(rel(DragLaw::Ganser(GanserK1::Isometric).cd(re, phi, None).unwrap(), ganser_printed(re, phi, 1.0)));
        }
        if re < 1000.0 {
            worst_cd = worst_cd.max(rel(DragLaw::SchillerNaumann.cd(re, 1.0, None).unwrap(), 24.0 / re * (1.0 + 0.15 * re.powf(0.687))));
        }
        let chi = 3.7 - 0.65 * (-(1.5 - re.log10()).powi(2) / 2.0).exp();
        for k in 0..=70 {
            let alpha = 0.3 + 0.01 * k as f64;
            let v = VoidageCorrection::DiFelice.factor(alpha, re).unwrap();
            worst_factor = worst_factor.max(rel(v.factor, alpha.powf(2.0 - chi)));
        }
    }
    eprintln!("shared ln Re: worst C_D deviation {worst_cd:.2e}, voidage factor {worst_factor:.2e}");
    assert!(worst_cd < SHARED_TOL && worst_factor < SHARED_TOL, "C_D {worst_cd:e}, factor {worst_factor:e}");
    // At alpha_f = 1 the factor is exactly 1, as with powf.
    assert_eq!(VoidageCorrection::DiFelice.factor(1.0, 37.0).unwrap().factor, 1.0);
}
