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
        let mut s = f64::NEG_INFINITY;
        for k in 0..3 {
            if self.open[k][0] {
                s = s.max(self.bounds[k][0] - p[k]);
            }
            if self.open[k][1] {
                s = s.max(p[k] - self.bounds[k][1]);
            }
        }
        s
    }
}

/// A level's buffer depth: whole dp covering the support 2h.
pub fn buffer_depth(case: &Case) -> f64 {
    scene::layers(case) as f64 * case.resolution.dp
}

/// The fine level's case: the same scene at dp / ratio (h follows dp through coefh).
pub fn fine_case(case: &Case) -> Case {
    let mut fine = case.clone();
    if let Some(r) = &case.refine {
        fine.resolution.dp = case.resolution.dp / r.ratio as f64;
    }
    fine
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
