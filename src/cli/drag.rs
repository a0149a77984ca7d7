//! `erodem drag`: the drag coefficient of one law at one (Re, phi, alpha), as JSON, so that
//! users can compare laws.

use clap::Args as ClapArgs;
use serde_json::{json, Map, Value};

use super::CliError;
use crate::coupling::{DragLaw, GanserK1, VoidageCorrection};

/// Arguments of `erodem drag`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Drag law: DiFelice, HaiderLevenspiel, Ganser, SchillerNaumann or none.
    #[arg(long)]
    pub model: String,
    /// Particle Reynolds number Re_p = rho_f d_v alpha_f |w| / mu (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub re: f64,
    /// Sphericity phi in (0, 1].
    #[arg(long, allow_hyphen_values = true)]
    pub phi: f64,
    /// Fluid volume fraction alpha_f in (0, 1], for the voidage factor alpha_f^(2-chi).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub alpha: f64,
    /// d_n/d_v for Ganser's orientation-dependent K1 (d_n: diameter of the circle of the
    /// projected area normal to the slip); without it Ganser uses the isometric K1.
    #[arg(long = "dn-over-dv", allow_hyphen_values = true)]
    pub dn_over_dv: Option<f64>,
}

/// Prints `{"model", "re", "phi", "alpha", "cd", ...}` with `chi` and `voidage_factor` for every
/// law but `none`, and `k1`, `k2`, `ganser_k1`, `dn_over_dv` for Ganser.
pub fn run(args: &Args) -> Result<(), CliError> {
    let value = evaluate(args)?;
    let text = serde_json::to_string_pretty(&value).map_err(|e| CliError::new(format!("cannot write JSON: {e}")))?;
    println!("{text}");
    Ok(())
}

/// The JSON object that `run` prints.
pub fn evaluate(args: &Args) -> Result<Value, CliError> {
    let err = |e: crate::coupling::CouplingError| CliError::new(e.to_string());
    let mut law = DragLaw::from_name(&args.model).map_err(err)?;
    if args.dn_over_dv.is_some() {
        if !matches!(law, DragLaw::Ganser(_)) {
            return Err(CliError::new(format!(
                "--dn-over-dv applies to the Ganser law only, not to {}; drop it or use --model Ganser",
                law.name()
            )));
        }
        law = law.with_ganser_k1(GanserK1::ProjectedArea);
    }
    if !(args.alpha.is_finite() && args.alpha > 0.0 && args.alpha <= 1.0) {
        return Err(CliError::new(format!("--alpha {} is out of range: give a fluid volume fraction in (0, 1]", args.alpha)));
    }
    let cd = law.cd(args.re, args.phi, args.dn_over_dv).map_err(err)?;
    let mut out = Map::new();
    out.insert("model".into(), json!(law.name()));
    out.insert("re".into(), json!(args.re));
    out.insert("phi".into(), json!(args.phi));
    out.insert("alpha".into(), json!(args.alpha));
    out.insert("cd".into(), json!(cd));
    if law != DragLaw::None {
        if let Some(v) = VoidageCorrection::DiFelice.factor(args.alpha, args.re) {
            out.insert("chi".into(), json!(v.chi));
            out.insert("voidage_factor".into(), json!(v.factor));
        }
    }
    if let (DragLaw::Ganser(option), Some((k1, k2))) = (law, law.ganser_factors(args.phi, args.dn_over_dv).map_err(err)?) {
        out.insert("ganser_k1".into(), json!(option.name()));
        out.insert("dn_over_dv".into(), json!(args.dn_over_dv));
        out.insert("k1".into(), json!(k1));
        out.insert("k2".into(), json!(k2));
    }
    Ok(Value::Object(out))
}
