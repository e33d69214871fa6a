//! Two resolution levels from one case (`[refine]`): the interface between them and the two
//! particle sets (sph's levels.rs steps them).
//!
//! The interface coordinate s(p) of the refine box: the largest signed distance of p beyond
//! any of the box's interface sides (the sides strictly inside the domain; a side on the
//! domain's bound is the domain's boundary for both levels). Negative inside the box (minus the
//! distance to the nearest interface side), positive outside. Then:
//!
//! | level  | fluid  | buffer (`LevelBuffer`) | nothing     |
//! |--------|--------|------------------------|-------------|
//! | fine   | s < 0  | 0 <= s < w_f           | s >= w_f    |
//! | coarse | s >= 0 | -w_c < s < 0           | s <= -w_c   |
//!
//! with w the level's buffer depth: as many of its dp as cover its kernel support 2h (the wall
//! layers' rule). So each level's fluid has a full support of its own particles, its buffer's
//! taking the other level's velocity and density. Walls are kept where they can reach their
//! level's fluid or buffer (within w plus a support of the level's region); bodies belong to the
//! fine level only and must lie inside the box.

use crate::scene::{self, InsideTest, Scene};
use crate::surface::Surface;
use anyhow::{Result, bail};
use flume_schema::Case;
use flume_schema::particles::{ParticleKind, ParticleSet};

/// The refine box and which of its sides are interfaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interface {
    pub bounds: [[f64; 2]; 3],
    pub open: [[bool; 2]; 3],
}

impl Interface {
    /// The case's interface (None without `[refine]`).
    pub fn of(case: &Case) -> Option<Interface> {
        Some(Interface {
            bounds: case.refine_box()?,
            open: case.refine_interfaces(),
        })
    }

    /// s(p): negative inside the box, positive beyond an interface side (module header).
    #[inline]
    pub fn s(&self, p: [f64; 3]) -> f64 {
        self.side(p).0
    }

    /// s(p) and the side that sets it, (axis, 0 low or 1 high): the one `p` is farthest beyond
    /// (inside the box, the nearest); the first of equals in x, y, z and low-high order.
    #[inline]
    pub fn side(&self, p: [f64; 3]) -> (f64, (usize, usize)) {
        let mut best = (f64::NEG_INFINITY, (0, 0));
        for k in 0..3 {
            for side in 0..2 {
                if !self.open[k][side] {
                    continue;
                }
                let d = if side == 0 {
                    self.bounds[k][0] - p[k]
                } else {
                    p[k] - self.bounds[k][1]
                };
                if d > best.0 {
                    best = (d, (k, side));
                }
            }
        }
        best
    }
}

/// A level's buffer depth: whole dp covering the support 2h.
pub fn buffer_depth(case: &Case) -> f64 {
    scene::layers(case) as f64 * case.resolution.dp
}

/// The fine level's case: the same scene at dp / ratio (h follows dp through coefh), its box
/// the coarse lattice's (Case::refine_box).
pub fn fine_case(case: &Case) -> Case {
    let mut fine = case.clone();
    if let (Some(r), Some(b)) = (&mut fine.refine, case.refine_box()) {
        fine.resolution.dp = case.resolution.dp / r.ratio as f64;
        r.x = b[0];
        if r.y.is_some() {
            r.y = Some(b[1]);
        }
        if r.z.is_some() {
            r.z = Some(b[2]);
        }
    }
    fine
}

/// The box's sides that `Case::refine_box` moved onto the coarse lattice's faces: (axis, given,
/// used), for gencase to say so.
pub fn moved_sides(case: &Case) -> Vec<(char, f64, f64)> {
    let (Some(given), Some(used)) = (case.refine_box_given(), case.refine_box()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (k, axis) in ['x', 'y', 'z'].into_iter().enumerate() {
        for side in 0..2 {
            if (given[k][side] - used[k][side]).abs() > 1e-12 {
                out.push((axis, given[k][side], used[k][side]));
            }
        }
    }
    out
}

/// The two levels' particles: (coarse, fine), each built by gencase's scene at its dp and cut to
/// its part (module header), the bodies' points found by `inside`.
pub fn split(case: &Case, surfaces: &[Surface], inside: InsideTest) -> Result<(Scene, Scene)> {
    let Some(iface) = Interface::of(case) else {
        bail!("{}: no [refine]", case.path.display());
    };
    let fine_case = fine_case(case);
    let (w_c, w_f) = (buffer_depth(case), buffer_depth(&fine_case));
    // Refused before any lattice is built: the box's x sides and their buffers against the open
    // boundaries' (only the x sides can meet them).
    if case.inlet.is_some() || case.outlet.is_some() {
        let [x0, x1] = case.open_water();
        let b = iface.bounds[0];
        for (side, edge) in b.into_iter().enumerate() {
            if iface.open[0][side] && (edge - w_c < x0 || edge + w_f > x1) {
                bail!(
                    "{}: the refine box's side x = {edge} and its buffers ({w_c:.4} m inside, {w_f:.4} m outside) reach an open boundary's buffer (open water {x0} to {x1} m)",
                    case.path.display()
                );
            }
        }
    }
    // The coarse level's bodies would be dropped: build it without them.
    let mut coarse_case = case.clone();
    coarse_case.body.clear();
    let mut coarse = scene::build_with(&coarse_case, &[], inside)?;
    let mut fine = scene::build_with(&fine_case, surfaces, inside)?;
    for (i, b) in fine.particles.position.iter().enumerate() {
        if fine.particles.kind[i] == ParticleKind::Body && iface.s(*b) > -w_f {
            bail!(
                "{}: body {} reaches the refine box's interface (a body particle at {:?}, {:.4} m from it; the fine level's buffer needs {w_f:.4} m): enlarge [refine]",
                case.path.display(),
                fine.particles.body[i],
                b,
                -iface.s(*b)
            );
        }
    }
    let (s_c, s_f) = (case.support(), fine_case.support());
    refill(
        &mut fine.particles,
        &coarse.particles,
        &fine_case,
        &iface,
        w_f,
        |idx| scene::in_bodies(&fine.bodies, idx),
    );
    cut(&mut coarse.particles, &iface, |kind, s| match kind {
        ParticleKind::Fluid if s >= 0.0 => Some(ParticleKind::Fluid),
        ParticleKind::Fluid if s > -w_c => Some(ParticleKind::LevelBuffer),
        ParticleKind::Fluid => None,
        ParticleKind::Wall => (s > -w_c - s_c).then_some(kind),
        _ => Some(kind),
    });
    cut(&mut fine.particles, &iface, |kind, s| match kind {
        ParticleKind::Fluid if s < 0.0 => Some(ParticleKind::Fluid),
        ParticleKind::Fluid if s < w_f => Some(ParticleKind::LevelBuffer),
        ParticleKind::Fluid => None,
        ParticleKind::Wall => (s < w_f + s_f).then_some(kind),
        // The open boundaries' buffers are the coarse level's.
        ParticleKind::InletBuffer | ParticleKind::OutletBuffer => None,
        _ => Some(kind),
    });
    Ok((coarse, fine))
}

/// The fine level's water made of the coarse level's: every coarse water cell (a `Fluid`
/// particle of the uncut coarse level) that reaches the fine level's region and buffer gives
/// its ratio^dim fine cells, less those inside a body of the fine level (`inside`, the fine
/// scene's inside test: a body is a shell of particles a support deep, and until 2026-12-18
/// only the cells holding a body particle were left out, so its hollow below the still level
/// was filled, a row of water inside the floating box of cases/waves2d_box_refine.toml that
/// took 10 % of its buoyancy); the fine scene's own water goes. Each level fills its still
/// water to its own lattice's nearest row (gencase's
/// rule: the cells whose centres are under the surface), so alone the fine level's top would
/// stand up to half a coarse dp off the coarse level's and the interface would start with a
/// step in the surface and water in neither level or in both; made of the coarse cells, the two
/// levels' water is the same to the cell (both lattices start at the domain's lower corner and
/// the box's sides lie on coarse faces, Case::refine_box).
fn refill(
    fine: &mut ParticleSet,
    coarse: &ParticleSet,
    fine_case: &Case,
    iface: &Interface,
    w_f: f64,
    inside: impl Fn([i64; 3]) -> bool,
) {
    let (dc, df) = (coarse.dp, fine.dp);
    let ratio = (dc / df).round() as i64;
    let dim3 = fine.dimension == 3;
    let d = &fine_case.domain;
    let origin = [d.x[0], d.y.map_or(0.0, |y| y[0]), d.z[0]];
    let index = |p: [f64; 3]| -> [i64; 3] {
        std::array::from_fn(|k| {
            if k == 1 && !dim3 {
                0
            } else {
                ((p[k] - origin[k]) / df).floor() as i64
            }
        })
    };
    let mass = fine_case.fluid.rho0 * df.powi(fine.dimension as i32);
    cut(fine, iface, |kind, _| {
        (kind != ParticleKind::Fluid).then_some(kind)
    });
    let ny = if dim3 { ratio } else { 1 };
    for c in (0..coarse.len()).filter(|&c| coarse.kind[c] == ParticleKind::Fluid) {
        let pc = coarse.position[c];
        // A coarse cell wholly beyond the fine buffer gives nothing (its centre half a coarse
        // diagonal from its farthest point).
        if iface.s(pc) >= w_f + dc {
            continue;
        }
        for a in 0..ratio {
            for b in 0..ny {
                for e in 0..ratio {
                    let off = [a, b, e];
                    let p: [f64; 3] = std::array::from_fn(|k| {
                        if k == 1 && !dim3 {
                            0.0
                        } else {
                            pc[k] - 0.5 * dc + (off[k] as f64 + 0.5) * df
                        }
                    });
                    // A body particle's cell is inside its body too (the scene makes body
                    // particles only in the cells its inside test holds).
                    if inside(index(p)) {
                        continue;
                    }
                    fine.push(
                        p,
                        coarse.velocity[c],
                        scene::density_at(fine_case, p),
                        mass,
                        ParticleKind::Fluid,
                        flume_schema::particles::NO_BODY,
                        [0.0; 3],
                        p,
                    );
                }
            }
        }
    }
}

/// Keeps the particles `keep(kind, s)` names, with the kind it gives, in their order.
fn cut(
    set: &mut ParticleSet,
    iface: &Interface,
    keep: impl Fn(ParticleKind, f64) -> Option<ParticleKind>,
) {
    let old = std::mem::take(set);
    *set = ParticleSet {
        dimension: old.dimension,
        dp: old.dp,
        h: old.h,
        ..Default::default()
    };
    for i in 0..old.len() {
        if let Some(kind) = keep(old.kind[i], iface.s(old.position[i])) {
            set.push(
                old.position[i],
                old.velocity[i],
                old.density[i],
                old.mass[i],
                kind,
                old.body[i],
                old.normal[i],
                old.surface[i],
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interface_coordinate_counts_only_the_sides_inside_the_domain() {
        // A 2D box over x in [0.3, 0.5], the whole depth: only the x sides are interfaces.
        let i = Interface {
            bounds: [[0.3, 0.5], [0.0, 0.0], [-0.3, 0.1]],
            open: [[true, true], [false, false], [false, false]],
        };
        assert!((i.s([0.4, 0.0, -0.1]) + 0.1).abs() < 1e-12);
        assert!((i.s([0.31, 0.0, -0.29]) + 0.01).abs() < 1e-12);
        assert!((i.s([0.25, 0.0, -0.1]) - 0.05).abs() < 1e-12);
        // Below the box's bottom (the domain's): still inside along x.
        assert!(i.s([0.4, 0.0, -0.5]) < 0.0);
        // A 3D box with every side open: outside a corner, the larger of the two distances.
        let j = Interface {
            bounds: [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]],
            open: [[true; 2]; 3],
        };
        assert!((j.s([1.2, 1.1, 0.5]) - 0.2).abs() < 1e-12);
        assert!((j.s([0.5, 0.5, 0.9]) + 0.1).abs() < 1e-12);
    }
}
