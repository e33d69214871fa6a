//! Particles of a scene: fluid on the lattice, wall layers, bodies from their surfaces.
//!
//! One lattice for everything, anchored at the domain's minimum corner: particle centres at
//! min + (i + 1/2) dp. Fluid, walls and bodies on the same lattice never overlap and sit dp
//! apart, and a particle's cell of volume dp^D lies inside what it represents. The one
//! exception is asked for by the case: a body with `lattice = "body"` is made upright on this
//! lattice and turned into its starting attitude, and the fluid keeps `MIN_GAP` dp from it.
//!
//! Particles are classified by lattice index with half-open ranges: the domain is the cells
//! 0..n_k along each axis, n_k = floor(L_k / dp) (an extent that is not a whole number of dp is
//! snapped down to one and the summary says so: the last fraction of dp stays empty), fluid is
//! made once per index however many regions claim it, and walls are the layers of cells just
//! outside the domain on the sides that have a wall, nowhere else.

use crate::geom::{self, V3, norm, sub};
use crate::section::Section;
use crate::surface::{NearestGrid, Surface};
use anyhow::{Result, bail};
use flume_schema::Case;
use flume_schema::case::{BodyLattice, Side};
use flume_schema::mesh::Mesh;
use flume_schema::particles::{NO_BODY, ParticleKind, ParticleSet};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::collections::HashSet;

/// What was made of one body.
#[derive(Debug, Clone)]
pub struct BodyStats {
    pub name: String,
    pub mesh_volume: f64,
    /// Lattice points inside the surface times dp^D (in 2D: the section's area).
    pub particle_volume: f64,
    pub particles: usize,
    /// Inside-test classification of the body's lattice cells, to clear the fluid there.
    inside: LatticeMask,
    /// A body on its own lattice (`lattice = "body"`): the flume's lattice cells outside its
    /// mesh but closer than `MIN_GAP` dp to one of its particles, cleared too.
    near: HashSet<[i64; 3]>,
}

/// Whether lattice cell `idx` lies inside one of `bodies` by its inside test (the cells the
/// fluid fill leaves empty: a body is a shell of particles a support deep, and its hollow
/// holds no particle but no water either).
pub fn in_bodies(bodies: &[BodyStats], idx: [i64; 3]) -> bool {
    bodies
        .iter()
        .any(|b| b.inside.get(idx) || b.near.contains(&idx))
}

/// The least distance, in dp, between a fluid particle and a particle of a body made on its own
/// lattice (`lattice = "body"`). The flume's lattice keeps every pair dp apart; two lattices
/// turned against each other put pairs across the surface anywhere from 0 to 2 dp apart, so
/// the fluid's points nearer than this are left empty. Half a dp: a fluid particle's cell then
/// never reaches past the nearest body particle's, and the water lost (a shell under dp / 2
/// thick over part of the wetted surface) is what the fluid closes in the first steps.
pub const MIN_GAP: f64 = 0.5;

/// Boolean mask over a box of lattice indices.
#[derive(Debug, Clone)]
struct LatticeMask {
    lo: [i64; 3],
    dims: [usize; 3],
    bits: Vec<bool>,
}

impl LatticeMask {
    fn get(&self, idx: [i64; 3]) -> bool {
        let mut lin = 0usize;
        for k in 0..3 {
            let d = idx[k] - self.lo[k];
            if d < 0 || d >= self.dims[k] as i64 {
                return false;
            }
            lin = lin * self.dims[k] + d as usize;
        }
        self.bits[lin]
    }
}

/// Lattice geometry of a case.
pub struct Lattice {
    pub dp: f64,
    pub origin: V3,
    pub dim: usize,
}

impl Lattice {
    pub fn new(case: &Case) -> Lattice {
        let d = &case.domain;
        Lattice {
            dp: case.resolution.dp,
            origin: [d.x[0], d.y.map_or(0.0, |y| y[0]), d.z[0]],
            dim: case.dimension as usize,
        }
    }
    pub fn point(&self, idx: [i64; 3]) -> V3 {
        std::array::from_fn(|k| {
            if self.dim == 2 && k == 1 {
                0.0
            } else {
                self.origin[k] + (idx[k] as f64 + 0.5) * self.dp
            }
        })
    }
    /// Index range [a, b) of lattice centres inside [lo, hi] along axis k.
    pub fn range(&self, k: usize, lo: f64, hi: f64) -> (i64, i64) {
        if self.dim == 2 && k == 1 {
            return (0, 1);
        }
        let a = ((lo - self.origin[k]) / self.dp - 0.5 - 1e-9).ceil() as i64;
        let b = ((hi - self.origin[k]) / self.dp - 0.5 + 1e-9).floor() as i64 + 1;
        (a, b.max(a))
    }

    /// Where the still water's lattice rows end: the top face of the highest row whose centre
    /// lies at or under z = 0 (the rule the fill and the inlet's rows follow). It is z = 0 only
    /// where the depth is a whole number of dp; elsewhere the water stands up to dp / 2 above or
    /// below the still level it is meant to have (0.033 m over 2 m: +13 mm).
    pub fn still_water_top(&self) -> f64 {
        let (_, b) = self.range(2, self.origin[2], 0.0);
        self.origin[2] + b as f64 * self.dp
    }
}

/// The domain as lattice cells: indices 0..cells[k] along each axis (0..1 for y in 2D).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DomainCells {
    pub cells: [i64; 3],
    /// The extent of each axis in dp (not whole where the extent was snapped).
    pub extent_dp: [f64; 3],
}

impl DomainCells {
    pub fn new(case: &Case) -> DomainCells {
        let d = &case.domain;
        let dp = case.resolution.dp;
        let y = d.y.unwrap_or([0.0, dp]);
        let extent_dp = [
            (d.x[1] - d.x[0]) / dp,
            if case.dimension == 3 {
                (y[1] - y[0]) / dp
            } else {
                1.0
            },
            (d.z[1] - d.z[0]) / dp,
        ];
        DomainCells {
            cells: extent_dp.map(|e| (e + 1e-9).floor() as i64),
            extent_dp,
        }
    }

    /// The axes whose extent is not a whole number of dp: (axis name, extent in dp, kept cells).
    pub fn snapped(&self) -> Vec<(&'static str, f64, i64)> {
        (0..3)
            .filter(|&k| (self.extent_dp[k] - self.cells[k] as f64).abs() > 1e-6)
            .map(|k| (["x", "y", "z"][k], self.extent_dp[k], self.cells[k]))
            .collect()
    }

    /// The far corner of the cells the lattice fills (the domain's, snapped down to whole dp).
    pub fn hi(&self, lat: &Lattice) -> V3 {
        std::array::from_fn(|k| {
            if lat.dim == 2 && k == 1 {
                0.0
            } else {
                lat.origin[k] + self.cells[k] as f64 * lat.dp
            }
        })
    }

    /// Whether a lattice index is a cell of the domain.
    pub fn contains(&self, idx: [i64; 3]) -> bool {
        (0..3).all(|k| idx[k] >= 0 && idx[k] < self.cells[k])
    }

    /// An index range clipped to the domain's cells along axis k.
    pub fn clip(&self, k: usize, r: (i64, i64)) -> (i64, i64) {
        let (a, b) = (r.0.max(0), r.1.min(self.cells[k]));
        (a, b.max(a))
    }
}

/// Number of boundary layers that completes a kernel support 2h.
pub fn layers(case: &Case) -> usize {
    layers_for(case.support(), case.resolution.dp)
}

/// The same for a support and a dp (a level's buffer is as many dp deep: refine.rs).
pub fn layers_for(support: f64, dp: f64) -> usize {
    (support / dp - 1e-9).ceil() as usize
}

fn bar(len: u64, what: &str) -> ProgressBar {
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent}% eta {eta}")
            .unwrap()
            .progress_chars("=> "),
    );
    b.set_message(what.to_string());
    b
}

/// Hydrostatic density under a free surface at height zs (Tait: p = B ((rho/rho0)^gamma - 1)).
pub fn hydrostatic_density(case: &Case, z: f64, zs: f64) -> f64 {
    let f = &case.fluid;
    if z >= zs {
        return f.rho0;
    }
    let b = f.rho0 * case.c0() * case.c0() / f.gamma;
    f.rho0 * (1.0 + f.rho0 * f.gravity * (zs - z) / b).powf(1.0 / f.gamma)
}

/// Height of the free surface above (x, y) at rest: still water (0) or the top of a fluid block
/// over that point; None where there is no fluid above.
fn surface_above(case: &Case, p: V3) -> Option<f64> {
    let mut zs = case.domain.still_water.then_some(0.0);
    let n = case.dimension as usize;
    for b in &case.fluid_block {
        let inside = p[0] >= b.min[0]
            && p[0] <= b.max[0]
            && (n == 2 || (p[1] >= b.min[1] && p[1] <= b.max[1]));
        if inside {
            let top = b.max[n - 1];
            zs = Some(zs.map_or(top, |z: f64| z.max(top)));
        }
    }
    zs
}

/// A fluid particle's density at rest: hydrostatic under the free surface above it.
pub fn density_at(case: &Case, p: V3) -> f64 {
    wall_density(case, p, p)
}

/// A wall particle's density: hydrostatic at its depth under the water that stands at its
/// surface point (beside a column, the column's height; its own (x, y) may lie outside it).
/// At its own position, the density of any particle (`density_at`).
fn wall_density(case: &Case, p: V3, s: V3) -> f64 {
    surface_above(case, s).map_or(case.fluid.rho0, |zs| hydrostatic_density(case, p[2], zs))
}

/// The flume's lattice a body is made on and how its points are found inside the mesh.
#[derive(Clone, Copy)]
struct BodyFill<'a> {
    lat: &'a Lattice,
    cells: &'a DomainCells,
    inside_test: InsideTest,
}

/// What `body_particles` makes: the body's particles and the inside mask, or the mask only (the
/// turned mesh of a body on its own lattice, which clears the fluid but whose particles are
/// not used: no surface search).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Make {
    Particles,
    MaskOnly,
}

/// Particleises body `bi` placed at `rotation` (3D: generalised winding number; 2D: its
/// section at y = 0).
fn body_particles(
    case: &Case,
    bi: usize,
    surface: &Surface,
    fill: BodyFill,
    rotation: V3,
    make: Make,
    set: &mut ParticleSet,
) -> Result<BodyStats> {
    let BodyFill {
        lat,
        cells,
        inside_test,
    } = fill;
    let b = &case.body[bi];
    let placed = surface.placed(b.cog, b.position, rotation);
    let dp = lat.dp;
    let radius = layers(case) as f64 * dp;
    let (lo, hi) = placed.bounds();
    let d = &case.domain;
    let yr = d.y.unwrap_or([0.0, 0.0]);
    // Clip to the domain (with symmetry_y0 the y < 0 half is not made).
    let lo = [lo[0].max(d.x[0]), lo[1].max(yr[0]), lo[2].max(d.z[0])];
    let hi = [hi[0].min(d.x[1]), hi[1].min(yr[1]), hi[2].min(d.z[1])];
    let r: Vec<(i64, i64)> = (0..3)
        .map(|k| cells.clip(k, lat.range(k, lo[k], hi[k])))
        .collect();
    let dims: [usize; 3] = std::array::from_fn(|k| (r[k].1 - r[k].0) as usize);
    let total = dims[0] * dims[1] * dims[2];
    let unflat = |n: usize| -> [i64; 3] {
        let z = n % dims[2];
        let y = (n / dims[2]) % dims[1];
        let x = n / (dims[1] * dims[2]);
        [r[0].0 + x as i64, r[1].0 + y as i64, r[2].0 + z as i64]
    };
    let section = (lat.dim == 2).then(|| Section::cut(&placed, 1e-7));
    let shell = make == Make::Particles;
    let grid = (lat.dim == 3 && shell).then(|| NearestGrid::new(&placed, radius));
    // 3D, closed: inside by crossings along the lattice's rows (inside.rs); else the winding
    // number point by point.
    let axis = |k: usize| -> Vec<f64> {
        (r[k].0..r[k].1)
            .map(|i| {
                let mut idx = [0i64; 3];
                idx[k] = i;
                lat.point(idx)[k]
            })
            .collect()
    };
    let rows = (lat.dim == 3 && inside_test == InsideTest::Rows)
        .then(|| {
            let (xs, ys, zs) = (axis(0), axis(1), axis(2));
            crate::inside::Rows {
                xs: &xs,
                ys: &ys,
                zs: &zs,
                dp,
            }
            .inside(&placed)
        })
        .flatten();
    let what = if shell { "" } else { " (turned, inside test)" };
    let progress = bar(total as u64, &format!("gencase: body {}{what}", b.name));
    let chunk = 4096;
    // (inside, Some(surface point, normal)) per lattice cell.
    let results: Vec<(bool, Option<(V3, V3)>)> = (0..total)
        .into_par_iter()
        .with_min_len(chunk)
        .map(|n| {
            if n % chunk == 0 {
                progress.inc(chunk as u64);
            }
            let p = lat.point(unflat(n));
            match &section {
                Some(sec) => {
                    let q2 = [p[0], p[2]];
                    if sec.winding(q2) <= 0.5 {
                        return (false, None);
                    }
                    if !shell {
                        return (true, None);
                    }
                    let near = sec
                        .nearest(q2)
                        .filter(|n| n.2 <= radius)
                        .map(|(q, seg, dist)| {
                            let s = [q[0], 0.0, q[1]];
                            let nrm = if dist > 1e-9 * dp {
                                geom::normalized(sub(s, p))
                            } else {
                                [sec.normals[seg][0], 0.0, sec.normals[seg][1]]
                            };
                            (s, nrm)
                        });
                    (true, near)
                }
                None => {
                    let inside = match &rows {
                        Some((mask, _)) => mask[n],
                        None => placed.winding(p) > 0.5,
                    };
                    let Some(g) = grid.as_ref().filter(|_| inside) else {
                        return (inside, None);
                    };
                    let near = g.nearest(p).map(|(q, tri, dist)| {
                        let nrm = if dist > 1e-9 * dp {
                            geom::normalized(sub(q, p))
                        } else {
                            placed.face_normal(tri)
                        };
                        (q, nrm)
                    });
                    (true, near)
                }
            }
        })
        .collect();
    progress.finish_and_clear();
    let mass = case.fluid.rho0 * dp.powi(lat.dim as i32);
    let mut count = 0;
    let mut inside_count = 0;
    for (n, (inside, near)) in results.iter().enumerate() {
        if *inside {
            inside_count += 1;
        }
        if let Some((s, nrm)) = near {
            let p = lat.point(unflat(n));
            set.push(
                p,
                [0.0; 3],
                density_at(case, p),
                mass,
                ParticleKind::Body,
                bi as u16,
                *nrm,
                *s,
            );
            count += 1;
        }
    }
    if inside_count == 0 {
        bail!(
            "body {:?}: no lattice point lies inside its surface at dp = {dp}: the body is thinner than the particle spacing",
            b.name
        );
    }
    let (mesh_volume, particle_volume) = match &section {
        Some(sec) => (sec.area(), inside_count as f64 * dp * dp),
        // With the symmetry plane only the y >= 0 half is made: compare with the mesh's half,
        // and refuse a body that is not symmetric (the case check holds its CG on the plane and
        // forbids roll and yaw; this catches a lopsided mesh).
        None if case.symmetry_y0 => {
            let (whole, half) = (placed.volume(), placed.volume_y_positive());
            if (2.0 * half / whole - 1.0).abs() > 1e-3 {
                bail!(
                    "body {:?}: its y >= 0 half holds {:.2} % of its volume, not 50 %: with symmetry_y0 the body must be symmetric about y = 0",
                    b.name,
                    100.0 * half / whole
                );
            }
            (half, inside_count as f64 * dp.powi(3))
        }
        None => (surface.volume(), inside_count as f64 * dp.powi(3)),
    };
    Ok(BodyStats {
        name: b.name.clone(),
        mesh_volume,
        particle_volume,
        particles: count,
        inside: LatticeMask {
            lo: [r[0].0, r[1].0, r[2].0],
            dims,
            bits: results.iter().map(|r| r.0).collect(),
        },
        near: HashSet::new(),
    })
}

/// Body `bi` on its own lattice (`lattice = "body"`): its particles made with the mesh upright at
/// its position, then turned by its rotation about the CG (positions, surface points, normals;
/// densities taken again where they now stand); the fluid is cleared where the turned mesh
/// stands, by its inside test on the flume's lattice, and within `MIN_GAP` dp of every particle.
fn body_on_own_lattice(
    case: &Case,
    bi: usize,
    surface: &Surface,
    fill: BodyFill,
    set: &mut ParticleSet,
) -> Result<BodyStats> {
    let b = &case.body[bi];
    let lat = fill.lat;
    let blank = || ParticleSet {
        dimension: set.dimension,
        dp: set.dp,
        h: set.h,
        ..Default::default()
    };
    let mut upright = blank();
    let made = body_particles(
        case,
        bi,
        surface,
        fill,
        [0.0; 3],
        Make::Particles,
        &mut upright,
    )?;
    // The turned mesh's inside test, for the fluid only.
    let placed = body_particles(
        case,
        bi,
        surface,
        fill,
        b.rotation,
        Make::MaskOnly,
        &mut blank(),
    )?;
    let turn = |p: V3| Mesh::place(p, b.position, b.position, b.rotation);
    let dp = lat.dp;
    // A lattice point within MIN_GAP dp of p is less than MIN_GAP + 0.5 cells from p's nearest
    // cell along each axis (the rounding moves by half a cell at most).
    let reach = (MIN_GAP + 0.5).ceil() as i64;
    let mut near = HashSet::new();
    for i in 0..upright.len() {
        let p = turn(upright.position[i]);
        let s = turn(upright.surface[i]);
        let n = Mesh::place(upright.normal[i], [0.0; 3], [0.0; 3], b.rotation);
        set.push(
            p,
            [0.0; 3],
            density_at(case, p),
            upright.mass[i],
            ParticleKind::Body,
            bi as u16,
            n,
            s,
        );
        // The flume's lattice cell holding p, and those around it within reach.
        let c: [i64; 3] = std::array::from_fn(|k| {
            if lat.dim == 2 && k == 1 {
                0
            } else {
                ((p[k] - lat.origin[k]) / dp - 0.5).round() as i64
            }
        });
        let span = |k: usize| if lat.dim == 2 && k == 1 { 0 } else { reach };
        for di in -span(0)..=span(0) {
            for dj in -span(1)..=span(1) {
                for dk in -span(2)..=span(2) {
                    let idx = [c[0] + di, c[1] + dj, c[2] + dk];
                    if norm(sub(lat.point(idx), p)) < MIN_GAP * dp {
                        near.insert(idx);
                    }
                }
            }
        }
    }
    Ok(BodyStats {
        inside: placed.inside,
        near,
        ..made
    })
}

/// The wall cells' index box: the domain's cells grown by the boundary layers on each side that
/// has a wall, and only there.
fn wall_box(case: &Case, cells: &DomainCells) -> [(i64, i64); 3] {
    let l = layers(case) as i64;
    let has = |s: Side| case.walls.as_ref().is_some_and(|w| w.sides.contains(&s));
    let grow = |side: Side| if has(side) { l } else { 0 };
    let mut r = [
        (-grow(Side::XMin), cells.cells[0] + grow(Side::XMax)),
        (-grow(Side::YMin), cells.cells[1] + grow(Side::YMax)),
        (-grow(Side::Bottom), cells.cells[2] + grow(Side::Top)),
    ];
    if case.dimension == 2 {
        r[1] = (0, 1);
    }
    r
}

/// Everything gencase makes of a case.
pub struct Scene {
    pub particles: ParticleSet,
    pub bodies: Vec<BodyStats>,
    pub layers: usize,
    /// The domain's lattice cells; `cells.snapped()` lists the extents snapped to whole dp.
    pub cells: DomainCells,
}

/// Builds the particles of a case; `surfaces[i]` is body i's checked surface (STL frame).
/// How a 3D body's lattice points are found inside its surface.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum InsideTest {
    /// Crossings along the lattice's rows (inside.rs), the winding number where a row grazes
    /// the mesh; for an open mesh, the winding number throughout.
    #[default]
    Rows,
    /// The generalised winding number at every point (points times triangles).
    Winding,
}

pub fn build(case: &Case, surfaces: &[Surface]) -> Result<Scene> {
    build_with(case, surfaces, InsideTest::default())
}

/// `build` with a choice of inside test (the particles are the same; `gencase --inside`).
pub fn build_with(case: &Case, surfaces: &[Surface], inside: InsideTest) -> Result<Scene> {
    let lat = Lattice::new(case);
    let dp = lat.dp;
    let dim = lat.dim;
    if case.periodic_y {
        let w = case.domain.y.expect("3D")[1] - case.domain.y.expect("3D")[0];
        if ((w / dp) - (w / dp).round()).abs() > 1e-6 {
            bail!(
                "domain.y width {w} m is not a whole number of particles at dp = {dp} m ({:.4}): a periodic lattice needs one",
                w / dp
            );
        }
    }
    let mut set = ParticleSet {
        dimension: case.dimension,
        dp,
        h: case.h(),
        ..Default::default()
    };
    let cells = DomainCells::new(case);
    let mut bodies = Vec::new();
    for (i, s) in surfaces.iter().enumerate() {
        let b = &case.body[i];
        let fill = BodyFill {
            lat: &lat,
            cells: &cells,
            inside_test: inside,
        };
        bodies.push(
            if b.lattice == BodyLattice::Body && b.rotation != [0.0; 3] {
                body_on_own_lattice(case, i, s, fill, &mut set)?
            } else {
                body_particles(case, i, s, fill, b.rotation, Make::Particles, &mut set)?
            },
        );
    }
    let mass = case.fluid.rho0 * dp.powi(dim as i32);
    let u0 = [case.current_u0(), 0.0, 0.0];
    let d = &case.domain;
    let inlet_end = case.inlet.as_ref().map(|i| d.x[0] + i.length);
    let outlet_start = case.outlet.as_ref().map(|o| d.x[1] - o.length);
    let in_body = |idx: [i64; 3]| in_bodies(&bodies, idx);
    let inner_lo = lat.origin;
    let inner_hi = cells.hi(&lat);

    // Fluid: still water below z = 0 and the fluid blocks, clipped to the domain's cells.
    let mut regions: Vec<(V3, V3)> = Vec::new();
    if d.still_water {
        regions.push((inner_lo, [inner_hi[0], inner_hi[1], 0.0]));
    }
    for b in &case.fluid_block {
        let (lo, hi) = if dim == 2 {
            ([b.min[0], 0.0, b.min[1]], [b.max[0], 0.0, b.max[1]])
        } else {
            (
                [b.min[0], b.min[1], b.min[2]],
                [b.max[0], b.max[1], b.max[2]],
            )
        };
        regions.push((lo, hi));
    }
    let ranges = |lo: V3, hi: V3| -> Vec<(i64, i64)> {
        (0..3)
            .map(|k| cells.clip(k, lat.range(k, lo[k], hi[k])))
            .collect()
    };
    let region_ranges: Vec<Vec<(i64, i64)>> =
        regions.iter().map(|(lo, hi)| ranges(*lo, *hi)).collect();
    let in_ranges =
        |r: &[(i64, i64)], idx: [i64; 3]| (0..3).all(|k| idx[k] >= r[k].0 && idx[k] < r[k].1);
    let total: i64 = region_ranges
        .iter()
        .map(|r| r.iter().map(|r| r.1 - r.0).product::<i64>())
        .sum();
    let progress = bar(total.max(0) as u64, "gencase: fluid");
    for (ri, r) in region_ranges.iter().enumerate() {
        for i in r[0].0..r[0].1 {
            progress.inc(((r[1].1 - r[1].0) * (r[2].1 - r[2].0)) as u64);
            for j in r[1].0..r[1].1 {
                for k in r[2].0..r[2].1 {
                    let idx = [i, j, k];
                    let p = lat.point(idx);
                    // A lattice index an earlier region (the still water, an earlier block)
                    // already made: by index, so a centre on a shared edge is made once.
                    let dup = region_ranges[..ri].iter().any(|e| in_ranges(e, idx));
                    if dup || in_body(idx) {
                        continue;
                    }
                    let kind = if inlet_end.is_some_and(|x| p[0] < x) {
                        ParticleKind::InletBuffer
                    } else if outlet_start.is_some_and(|x| p[0] > x) {
                        ParticleKind::OutletBuffer
                    } else {
                        ParticleKind::Fluid
                    };
                    set.push(p, u0, density_at(case, p), mass, kind, NO_BODY, [0.0; 3], p);
                }
            }
        }
    }
    progress.finish_and_clear();

    // Walls: the cells of the grown box outside the domain's cells (the box grows only on the
    // sides that have a wall).
    if case.walls.is_some() {
        let r = wall_box(case, &cells);
        for i in r[0].0..r[0].1 {
            for j in r[1].0..r[1].1 {
                for k in r[2].0..r[2].1 {
                    if cells.contains([i, j, k]) {
                        continue;
                    }
                    let p = lat.point([i, j, k]);
                    // Nearest point of the domain box: the wall surface; normal towards the fluid.
                    let s: V3 = std::array::from_fn(|c| {
                        if dim == 2 && c == 1 {
                            0.0
                        } else {
                            p[c].clamp(inner_lo[c], inner_hi[c])
                        }
                    });
                    let n = geom::normalized(sub(s, p));
                    debug_assert!(norm(n) > 0.5);
                    set.push(
                        p,
                        [0.0; 3],
                        wall_density(case, p, s),
                        mass,
                        ParticleKind::Wall,
                        NO_BODY,
                        n,
                        s,
                    );
                }
            }
        }
    }
    set.check().map_err(anyhow::Error::msg)?;
    Ok(Scene {
        particles: set,
        bodies,
        layers: layers(case),
        cells,
    })
}
