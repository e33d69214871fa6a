//! `rao savitsky`: the calm-water running attitude of a prismatic planing hull by Savitsky's
//! method (D. Savitsky, "Hydrodynamic design of planing hulls", Marine Technology 1(1), 1964),
//! the reference the calm-water SPH run is compared with (docs/near_field.md).
//!
//! With b the chine beam, beta the deadrise [deg], tau the trim [deg], lambda the mean wetted
//! length over b, C_V = V / sqrt(g b) and C_Lbeta = Delta / (rho V^2 b^2 / 2):
//!
//! ```text
//! lift:      C_Lbeta = C_L0 - 0.0065 beta C_L0^0.60,
//!            C_L0 = tau^1.1 (0.0120 lambda^0.5 + 0.0055 lambda^2.5 / C_V^2)
//! pressure:  l_p / (lambda b) = 0.75 - 1 / (5.21 C_V^2 / lambda^2 + 2.39)   (from the transom)
//! friction:  V_m = V sqrt(1 - (0.0120 tau^1.1 lambda^0.5 - 0.0065 beta (0.0120 tau^1.1 lambda^0.5)^0.6) / (lambda cos tau)),
//!            D_f = rho V_m^2 lambda b^2 C_f / (2 cos beta),   C_f = 0.075 / (log10(V_m lambda b / nu) - 2)^2  (ITTC 1957)
//! balance:   Delta c cos tau + D_f a = 0 about the CG,  c = LCG - l_p,  a = VCG - (b / 4) tan beta
//! ```
//!
//! (the general equation with the thrust, here the tow, through the CG: no thrust moment). The
//! wetted keel and chine lengths are L_K, C = lambda b +- b tan beta / (2 pi tan tau), the keel's
//! depth at the transom d = L_K sin tau. Valid for 0.60 <= C_V <= 13, 1 <= lambda <= 4,
//! 2 <= tau <= 15 deg (Savitsky's range; outside it the result is flagged).
//!
//! Where the default hull departs from Savitsky's prismatic hull: its deadrise is warped (14 deg
//! at the transom, more forward: docs/default_hull.md), its chine beam narrows forward of 45 %
//! of L_OA, and its forefoot rises; the transom deadrise and the parallel part's chine beam are
//! the prismatic equivalents, and the wetted length must stay on the parallel part for them to
//! hold.

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use std::path::PathBuf;

/// rao savitsky: a planing hull's calm-water trim, wetted length and sinkage by Savitsky (1964).
///
/// Takes the mass, the CG (LCG from the transom = -cog.x, VCG above the keel = cog.z in the STL
/// frame of docs/conventions.md), the speed (the current U0), rho and g from the case's body 0,
/// the chine beam and deadrise from the options (the defaults are the default hull's parallel
/// part and transom: docs/default_hull.md), and prints the running trim, the mean wetted length
/// over beam, the centre of pressure, the keel's draft at the transom, the CG's rise and the trim
/// change from the case's rest attitude, and the resistance; -o writes them as quantity,value.
///
/// Example:
///   rao savitsky --case cases/case3.toml
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct SavitskyArgs {
    /// The case (its body 0, current and fluid).
    #[arg(long)]
    pub case: PathBuf,
    /// Chine beam b [m].
    #[arg(long, default_value_t = 0.3908)]
    pub chine_beam: f64,
    /// Deadrise [deg].
    #[arg(long, default_value_t = 14.0)]
    pub deadrise: f64,
    /// Speed [m/s] (default: the case's current).
    #[arg(long)]
    pub speed: Option<f64>,
    /// Kinematic viscosity [m^2/s] (fresh water at 20 C).
    #[arg(long, default_value_t = 1.0e-6)]
    pub nu: f64,
    /// A calm-water run of the case (its body_<name>.csv): its mean trim, CG rise and
    /// resistance over the last --window seconds beside Savitsky's, with their drift (the
    /// window's second half's mean less its first's) to show whether it had settled.
    #[arg(long)]
    pub run: Option<PathBuf>,
    #[arg(long, default_value_t = 1.0)]
    pub window: f64,
    /// Output CSV (quantity,value).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// A run's mean over [t1 - window, t1] and its drift, of body_<name>.csv columns.
fn run_means(path: &std::path::Path, window: f64, columns: &[&str]) -> Result<Vec<(f64, f64)>> {
    let t = flume_schema::csvio::Table::read(path)?;
    let time = t.f64_column("time_s")?;
    let end = *time
        .last()
        .with_context(|| format!("{}: no rows", path.display()))?;
    if end - time[0] < window {
        bail!(
            "{}: the run spans {:.3} s, less than the --window of {window} s",
            path.display(),
            end - time[0]
        );
    }
    let (from, mid) = (end - window, end - 0.5 * window);
    columns
        .iter()
        .map(|c| {
            let v = t.f64_column(c)?;
            let mean = |lo: f64, hi: f64| {
                let s: Vec<f64> = (0..time.len())
                    .filter(|&i| time[i] >= lo && time[i] <= hi)
                    .map(|i| v[i])
                    .collect();
                s.iter().sum::<f64>() / s.len().max(1) as f64
            };
            Ok((mean(from, end), mean(mid, end) - mean(from, mid)))
        })
        .collect()
}

/// A prismatic planing hull at speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planing {
    pub mass: f64,
    pub lcg: f64,
    pub vcg: f64,
    pub beam: f64,
    /// Deadrise [deg].
    pub beta: f64,
    pub speed: f64,
    pub rho: f64,
    pub g: f64,
    /// Kinematic viscosity; None leaves friction out (D_f = 0).
    pub nu: Option<f64>,
}

/// Its running attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Trim [deg].
    pub tau: f64,
    pub lambda: f64,
    pub cv: f64,
    pub cl_beta: f64,
    pub cl0: f64,
    /// Centre of pressure from the transom [m].
    pub lp: f64,
    pub friction: f64,
    /// Wetted keel and chine lengths [m].
    pub keel: f64,
    pub chine: f64,
    /// The keel's depth below the still water at the transom [m].
    pub draft: f64,
    /// The CG's height above the still water [m].
    pub z_cg: f64,
    /// Horizontal force to tow it [N].
    pub resistance: f64,
    /// Inside Savitsky's range of C_V, lambda and tau.
    pub in_range: bool,
}

/// C_L0 from C_Lbeta (Newton on C_L0 - 0.0065 beta C_L0^0.6 = C_Lbeta).
pub fn cl0_of(cl_beta: f64, beta: f64) -> f64 {
    let mut x = cl_beta;
    for _ in 0..60 {
        let f = x - 0.0065 * beta * x.powf(0.6) - cl_beta;
        let d = 1.0 - 0.0039 * beta * x.powf(-0.4);
        let next = (x - f / d).max(1e-12);
        if (next - x).abs() < 1e-15 {
            break;
        }
        x = next;
    }
    x
}

/// lambda such that C_L0 = tau^1.1 (0.0120 lambda^0.5 + 0.0055 lambda^2.5 / C_V^2) (increasing
/// in lambda: bisection).
pub fn lambda_of(cl0: f64, tau: f64, cv: f64) -> f64 {
    let f = |l: f64| tau.powf(1.1) * (0.012 * l.sqrt() + 0.0055 * l.powf(2.5) / (cv * cv)) - cl0;
    let (mut lo, mut hi) = (1e-6, 1.0);
    while f(hi) < 0.0 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// The centre of pressure's distance from the transom for lambda at C_V.
pub fn lp_of(lambda: f64, b: f64, cv: f64) -> f64 {
    lambda * b * (0.75 - 1.0 / (5.21 * cv * cv / (lambda * lambda) + 2.39))
}

impl Planing {
    /// The attitude at trim tau [deg] with the lift balanced (the moment not yet).
    pub fn at_trim(&self, tau: f64) -> Attitude {
        let (b, v) = (self.beam, self.speed);
        let cv = v / (self.g * b).sqrt();
        let weight = self.mass * self.g;
        let cl_beta = weight / (0.5 * self.rho * v * v * b * b);
        let cl0 = cl0_of(cl_beta, self.beta);
        let lambda = lambda_of(cl0, tau, cv);
        let lp = lp_of(lambda, b, cv);
        let t = tau.to_radians();
        let friction = match self.nu {
            None => 0.0,
            Some(nu) => {
                let c = 0.012 * tau.powf(1.1) * lambda.sqrt();
                let dv = (c - 0.0065 * self.beta * c.powf(0.6)) / (lambda * t.cos());
                let vm = v * (1.0 - dv).max(0.0).sqrt();
                let re = vm * lambda * b / nu;
                let cf = 0.075 / (re.log10() - 2.0).powi(2);
                0.5 * self.rho * vm * vm * lambda * b * b * cf / self.beta.to_radians().cos()
            }
        };
        let spread = b * self.beta.to_radians().tan() / (2.0 * std::f64::consts::PI * t.tan());
        let (keel, chine) = (lambda * b + spread, lambda * b - spread);
        let draft = keel * t.sin();
        let z_cg = -draft + self.vcg * t.cos() + self.lcg * t.sin();
        Attitude {
            tau,
            lambda,
            cv,
            cl_beta,
            cl0,
            lp,
            friction,
            keel,
            chine,
            draft,
            z_cg,
            resistance: weight * t.tan() + friction / t.cos(),
            in_range: (0.6..=13.0).contains(&cv)
                && (1.0..=4.0).contains(&lambda)
                && (2.0..=15.0).contains(&tau),
        }
    }

    /// The moment about the CG at trim tau, Delta c cos tau + D_f a (zero at equilibrium).
    pub fn moment(&self, tau: f64) -> f64 {
        let a = self.at_trim(tau);
        let c = self.lcg - a.lp;
        let arm = self.vcg - 0.25 * self.beam * self.beta.to_radians().tan();
        self.mass * self.g * c * tau.to_radians().cos() + a.friction * arm
    }

    /// The equilibrium trim: the moment's root between 0.5 and 30 deg (bisection).
    pub fn equilibrium(&self) -> Result<Attitude> {
        let (mut lo, mut hi) = (0.5, 30.0);
        let (flo, fhi) = (self.moment(lo), self.moment(hi));
        if flo.signum() == fhi.signum() {
            bail!(
                "no trim between {lo} and {hi} deg balances the moment (Delta c cos tau + D_f a = {flo:.4} and {fhi:.4} N m): the CG is outside the pressure's reach"
            );
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.moment(mid).signum() == flo.signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(self.at_trim(0.5 * (lo + hi)))
    }
}

pub fn run(args: &SavitskyArgs) -> Result<()> {
    let case = Case::load(&args.case)?;
    let b = case
        .body
        .first()
        .with_context(|| format!("{}: no [[body]]", args.case.display()))?;
    let speed = args.speed.unwrap_or(case.current_u0());
    if !(speed > 0.0 && args.chine_beam > 0.0 && (0.0..60.0).contains(&args.deadrise)) {
        bail!(
            "speed {speed} m/s, chine beam {} m, deadrise {} deg: a speed and a beam above 0 and a deadrise in [0, 60) are needed",
            args.chine_beam,
            args.deadrise
        );
    }
    let p = Planing {
        mass: b.mass,
        lcg: -b.cog[0],
        vcg: b.cog[2],
        beam: args.chine_beam,
        beta: args.deadrise,
        speed,
        rho: case.fluid.rho0,
        g: case.fluid.gravity,
        nu: Some(args.nu),
    };
    let a = p.equilibrium()?;
    let rest_trim = b.rotation[1].to_degrees();
    let rows: Vec<(&str, String)> = vec![
        ("speed_m_s", format!("{speed}")),
        ("cv", format!("{:.4}", a.cv)),
        ("cl_beta", format!("{:.5}", a.cl_beta)),
        ("trim_deg", format!("{:.3}", a.tau)),
        (
            "trim_change_from_rest_deg",
            format!("{:.3}", a.tau - rest_trim),
        ),
        ("lambda", format!("{:.4}", a.lambda)),
        ("wetted_keel_m", format!("{:.4}", a.keel)),
        ("wetted_chine_m", format!("{:.4}", a.chine)),
        ("centre_of_pressure_from_transom_m", format!("{:.4}", a.lp)),
        ("draft_at_transom_m", format!("{:.4}", a.draft)),
        ("cg_height_m", format!("{:.4}", a.z_cg)),
        (
            "cg_rise_from_rest_m",
            format!("{:.4}", a.z_cg - b.position[2]),
        ),
        ("friction_n", format!("{:.3}", a.friction)),
        ("resistance_n", format!("{:.3}", a.resistance)),
        ("in_savitsky_range", a.in_range.to_string()),
    ];
    let mut rows: Vec<(String, String)> =
        rows.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
    if let Some(run) = &args.run {
        let path = run.join(format!("body_{}.csv", b.name));
        let m = run_means(&path, args.window, &["pitch_rad", "z_m", "fx_n"])?;
        let (trim, rise, drag) = (m[0].0.to_degrees(), m[1].0 - b.position[2], m[2].0);
        for (k, v) in [
            ("run_trim_deg", format!("{trim:.3}")),
            ("run_trim_drift_deg", format!("{:.3}", m[0].1.to_degrees())),
            ("run_cg_rise_from_rest_m", format!("{rise:.4}")),
            ("run_cg_drift_m", format!("{:.4}", m[1].1)),
            ("run_resistance_n", format!("{drag:.3}")),
            ("trim_difference_deg", format!("{:.3}", trim - a.tau)),
            (
                "cg_rise_difference_m",
                format!("{:.4}", rise - (a.z_cg - b.position[2])),
            ),
            (
                "resistance_difference_pct",
                format!("{:.1}", 100.0 * (drag / a.resistance - 1.0)),
            ),
        ] {
            rows.push((k.to_string(), v));
        }
    }
    for (k, v) in &rows {
        println!("{k:<34} {v}");
    }
    let rows: Vec<(&str, String)> = rows.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    if !a.in_range {
        eprintln!(
            "rao savitsky: warning: C_V {:.3}, lambda {:.3}, tau {:.3} deg: outside Savitsky's range (0.6-13, 1-4, 2-15 deg)",
            a.cv, a.lambda, a.tau
        );
    }
    if let Some(o) = &args.output {
        flume_schema::atomic::write_atomic(o, |w| flume_schema::csvio::Quantities::write(&rows, w))
            .with_context(|| format!("writing {}", o.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hull(nu: Option<f64>) -> Planing {
        Planing {
            mass: 20.91,
            lcg: 0.5674,
            vcg: 0.1984,
            beam: 0.3908,
            beta: 14.0,
            speed: 3.5,
            rho: 1000.0,
            g: 9.81,
            nu,
        }
    }

    #[test]
    fn without_friction_the_pressure_centre_sits_under_the_cg_as_the_closed_chain_says() {
        // With D_f = 0 the balance is l_p = LCG, which fixes lambda alone (the centre-of-pressure
        // relation at C_V), then C_L0 from C_Lbeta and tau from the lift: a chain in the other
        // order than the solver's search over tau.
        let p = hull(None);
        let a = p.equilibrium().unwrap();
        let cv = p.speed / (p.g * p.beam).sqrt();
        let (mut lo, mut hi) = (0.1, 10.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if lp_of(mid, p.beam, cv) < p.lcg {
                lo = mid
            } else {
                hi = mid
            }
        }
        let lambda = 0.5 * (lo + hi);
        let cl_beta = p.mass * p.g / (0.5 * p.rho * p.speed.powi(2) * p.beam.powi(2));
        let cl0 = cl0_of(cl_beta, p.beta);
        let tau =
            (cl0 / (0.012 * lambda.sqrt() + 0.0055 * lambda.powf(2.5) / (cv * cv))).powf(1.0 / 1.1);
        assert!((a.lambda - lambda).abs() < 1e-9, "{} vs {lambda}", a.lambda);
        assert!((a.tau - tau).abs() < 1e-9, "{} vs {tau}", a.tau);
        assert!((a.lp - p.lcg).abs() < 1e-9);
        // The lift relations hold at the answer.
        assert!((cl0 - 0.0065 * p.beta * cl0.powf(0.6) - cl_beta).abs() < 1e-12);
    }

    #[test]
    fn friction_below_the_cg_moves_the_pressure_forward_and_adds_resistance() {
        let dry = hull(None).equilibrium().unwrap();
        let wet = hull(Some(1e-6)).equilibrium().unwrap();
        // D_f a > 0 pitches the bow down: the lift must act ahead of the CG to hold it.
        assert!(wet.lp > 0.5674 && wet.friction > 0.0);
        assert!(wet.resistance > 20.91 * 9.81 * wet.tau.to_radians().tan());
        assert!((wet.tau - dry.tau).abs() < 2.0);
        // The default hull at 3.5 m/s (C_V 1.79) planes inside Savitsky's range.
        assert!(wet.in_range, "{wet:?}");
        assert!((wet.cv - 1.788).abs() < 1e-3);
        // Faster, flatter: the trim falls with speed past the hump.
        let fast = Planing {
            speed: 5.0,
            ..hull(Some(1e-6))
        }
        .equilibrium()
        .unwrap();
        assert!(fast.tau < wet.tau, "{} vs {}", fast.tau, wet.tau);
    }
}
