//! The default hull: a parametric hard-chine planing hull fitted to Table 1 of the paper
//! (docs/default_hull.md). The C2s lines are not published; this hull has the C2s's main
//! dimensions and, floating at rest with 20.91 kg, a waterline close to its L_WL and B_WL with the
//! CG at LCG = 0.394 L_WL from the transom.
//!
//! Frame: origin at the keel at the transom, bow towards -x, z up. Sections are pentagons: keel,
//! two hard chines joined to the keel by straight (deadrise) bottom lines, two deck edges above
//! flared topsides. Along the hull the deadrise grows from the transom to the bow (warped bottom),
//! the chines and the deck narrow towards the bow, the keel rises in the forefoot (bow rake) and
//! the deck rises with the sheer. The stern is a flat vertical transom; the bow ends in a narrow
//! flat stem a few millimetres wide, which keeps every triangle non-degenerate.

use crate::geom::V3;
use crate::hydrostatics::{self, Floating};
use crate::surface::Surface;
use flume_schema::mesh::Mesh;
use flume_schema::reference;

/// The parameters of the hull, lengths in metres, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullParams {
    pub loa: f64,
    /// Half-beam at the chine over the parallel part.
    pub chine_half_beam: f64,
    /// Half-beam at the deck edge over the parallel part (flare: above the chine's).
    pub deck_half_beam: f64,
    /// Deck height above the keel at the transom.
    pub depth: f64,
    /// Sheer: extra deck height at the bow.
    pub sheer: f64,
    pub deadrise_transom: f64,
    pub deadrise_bow: f64,
    /// Fraction of the length (from the transom) where the beam starts to narrow.
    pub taper_start: f64,
    /// Fraction of the length where the keel starts to rise (forefoot).
    pub rise_start: f64,
    /// Keel height at the stem, as a fraction of the deck height there.
    pub stem_rise: f64,
    /// Half-width of the flat stem.
    pub stem_half_width: f64,
    pub stations: usize,
}

impl Default for HullParams {
    fn default() -> Self {
        HullParams {
            loa: 1.567,
            chine_half_beam: 0.19,
            deck_half_beam: 0.2175,
            depth: 0.30,
            sheer: 0.04,
            deadrise_transom: 14f64.to_radians(),
            deadrise_bow: 40f64.to_radians(),
            taper_start: 0.45,
            rise_start: 0.60,
            stem_rise: 0.55,
            stem_half_width: 0.004,
            stations: 90,
        }
    }
}

/// One section: keel, chine (+y), deck edge (+y), deck edge (-y), chine (-y).
fn section(p: &HullParams, xi: f64) -> [V3; 5] {
    let x = -xi * p.loa;
    // Beam: constant, then an elliptic taper to the stem.
    let taper = if xi <= p.taper_start {
        1.0
    } else {
        let s = (xi - p.taper_start) / (1.0 - p.taper_start);
        (1.0 - s * s).max(0.0).sqrt()
    };
    let bc = (p.chine_half_beam * taper).max(p.stem_half_width);
    let bd = (p.deck_half_beam * taper).max(p.stem_half_width).max(bc);
    let zd = p.depth + p.sheer * xi * xi;
    let zk = if xi <= p.rise_start {
        0.0
    } else {
        let s = (xi - p.rise_start) / (1.0 - p.rise_start);
        p.stem_rise * zd * s.powf(1.8)
    };
    // Warped bottom: the deadrise grows with the square of the distance from the transom.
    let beta = p.deadrise_transom + (p.deadrise_bow - p.deadrise_transom) * xi * xi;
    let zc = (zk + bc * beta.tan()).min(zd - 0.02);
    [
        [x, 0.0, zk],
        [x, bc, zc],
        [x, bd, zd],
        [x, -bd, zd],
        [x, -bc, zc],
    ]
}

/// The closed, outward-oriented surface of the hull.
pub fn mesh(p: &HullParams) -> Mesh {
    let n = p.stations.max(4);
    // Stations cluster towards the bow, where the shape changes fastest.
    let xis: Vec<f64> = (0..=n)
        .map(|i| 1.0 - (1.0 - i as f64 / n as f64).powf(1.4))
        .collect();
    let mut vertices = Vec::new();
    for &xi in &xis {
        vertices.extend(section(p, xi));
    }
    let mut triangles = Vec::new();
    let v = |s: usize, k: usize| s * 5 + k % 5;
    for s in 0..n {
        for k in 0..5 {
            // Quad between stations s and s + 1 on side k; orientation fixed below.
            let (a, b, c, d) = (v(s, k), v(s, k + 1), v(s + 1, k + 1), v(s + 1, k));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    // Transom and stem caps (convex pentagons: fans).
    for (s, flip) in [(0, false), (n, true)] {
        for k in 1..4 {
            let t = [v(s, 0), v(s, k), v(s, k + 1)];
            triangles.push(if flip { [t[0], t[2], t[1]] } else { t });
        }
    }
    let mut mesh = Mesh {
        vertices,
        triangles,
    };
    // Orient outwards (positive enclosed volume).
    let s = Surface::new(&mesh);
    mesh.triangles = s.triangles;
    mesh
}

/// Table 1 targets.
#[derive(Debug, Clone, Copy)]
pub struct Targets {
    pub loa: f64,
    pub lwl: f64,
    pub bwl: f64,
    pub beam: f64,
    pub mass: f64,
    pub lcg_over_lwl: f64,
    pub vcg_over_bwl: f64,
}

impl Targets {
    pub fn table1() -> Targets {
        let q = |n| reference::hull(n).expect("Table 1");
        Targets {
            loa: q("length_overall"),
            lwl: q("length_waterline"),
            bwl: q("beam_waterline"),
            beam: q("beam"),
            mass: q("mass"),
            lcg_over_lwl: q("longitudinal_cg_over_lwl"),
            vcg_over_bwl: q("vertical_cg_over_bwl"),
        }
    }
    /// CG in the hull frame: LCG ahead of the transom, VCG above the keel.
    pub fn cog(&self) -> V3 {
        [
            -self.lcg_over_lwl * self.lwl,
            0.0,
            self.vcg_over_bwl * self.bwl,
        ]
    }
}

/// A fitted hull and how it floats.
#[derive(Debug, Clone)]
pub struct FittedHull {
    pub params: HullParams,
    pub mesh: Mesh,
    pub floating: Floating,
    pub iterations: usize,
}

/// Fits the chine beam (B_WL) and the start of the forefoot (L_WL) so that the hull, floating
/// with Table 1's mass and CG, has Table 1's waterline. The trim at rest is what the shape gives
/// (reported, not fitted: Table 1 does not state it). Deterministic: the same targets always give
/// the same mesh.
pub fn fit(t: &Targets, rho: f64) -> Result<FittedHull, String> {
    fit_within(t, rho, FIT_ITERATIONS)
}

/// Iterations `fit` allows; it converges in about 10.
pub const FIT_ITERATIONS: usize = 60;
/// Relative error of B_WL and L_WL at which the fit stops.
pub const FIT_TOLERANCE: f64 = 1e-5;

/// `fit` with at most `iterations` iterations: an error, not the last iterate, if the waterline
/// is not within FIT_TOLERANCE of the targets by then.
pub fn fit_within(t: &Targets, rho: f64, iterations: usize) -> Result<FittedHull, String> {
    let mut p = HullParams {
        loa: t.loa,
        deck_half_beam: t.beam / 2.0,
        ..Default::default()
    };
    let cog = t.cog();
    let mut worst = (f64::NAN, f64::NAN);
    for it in 0..iterations {
        let m = mesh(&p);
        let f = hydrostatics::float(&Surface::new(&m), cog, t.mass, rho)?;
        let (e_b, e_l) = (f.bwl / t.bwl - 1.0, f.lwl / t.lwl - 1.0);
        worst = (e_b, e_l);
        if std::env::var_os("FLUME_FIT_DEBUG").is_some() {
            eprintln!(
                "fit {it}: bwl {e_b:+.2e} lwl {e_l:+.2e} trim {:+.2e} {p:?}",
                f.pitch
            );
        }
        if e_b.abs() < FIT_TOLERANCE && e_l.abs() < FIT_TOLERANCE {
            return Ok(FittedHull {
                params: p,
                mesh: m,
                floating: f,
                iterations: it + 1,
            });
        }
        p.chine_half_beam = (p.chine_half_beam / (1.0 + 0.8 * e_b)).min(p.deck_half_beam);
        // A later forefoot keeps the keel down longer: a longer waterline.
        p.rise_start = (p.rise_start - e_l * t.lwl / t.loa).clamp(0.3, 0.95);
    }
    Err(format!(
        "the default hull's fit did not converge in {iterations} iterations: its waterline beam is {:+.2e} and its waterline length {:+.2e} off Table 1 (tolerance {FIT_TOLERANCE:e})",
        worst.0, worst.1
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parametric_hull_is_closed_and_outward() {
        let m = mesh(&HullParams::default());
        let s = Surface::new(&m);
        assert!(s.report.is_closed(), "{}", s.report.describe());
        assert_eq!(s.report.degenerate, 0);
        assert_eq!(s.report.flipped, 0);
        assert!(!s.report.inverted);
        assert!(s.volume() > 0.05);
    }
}

#[cfg(test)]
mod fit_tests {
    use super::*;

    #[test]
    fn a_fit_that_does_not_converge_says_so() {
        let t = Targets::table1();
        let Err(e) = fit_within(&t, 1000.0, 1) else {
            panic!("one iteration is not enough")
        };
        assert!(e.contains("did not converge in 1 iterations"), "{e}");
        let ok = fit(&t, 1000.0).unwrap();
        assert!(ok.iterations < FIT_ITERATIONS);
    }
}
