//! Hydrostatics of a closed surface: the submerged volume and its centroid below z = 0 by the
//! divergence theorem over the wetted part (the waterplane adds nothing since z = 0 there), and
//! the floating position (CG height and trim) where buoyancy balances weight and pitch moment.

use crate::geom::{V3, cross, sub};
use crate::surface::Surface;
use flume_schema::mesh::Mesh;

/// Submerged volume and centroid of a surface already placed in the domain frame.
pub fn submerged(s: &Surface) -> (f64, V3) {
    let mut v = 0.0;
    let mut m = [0.0; 3]; // first moments
    for i in 0..s.triangles.len() {
        let (a, b, c) = s.tri(i);
        for t in clip_below(a, b, c) {
            // Vector area N; integrals of polynomials of degree <= 2 over the flat triangle are
            // exact with the three edge midpoints.
            let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
            let nz = 0.5 * n[2];
            let mids = [mid(t[0], t[1]), mid(t[1], t[2]), mid(t[2], t[0])];
            let avg = |f: &dyn Fn(V3) -> f64| mids.iter().map(|&p| f(p)).sum::<f64>() / 3.0;
            v += nz * avg(&|p| p[2]); // div (0,0,z) = 1
            m[0] += nz * avg(&|p| p[0] * p[2]); // div (0,0,x z) = x
            m[1] += nz * avg(&|p| p[1] * p[2]);
            m[2] += nz * avg(&|p| 0.5 * p[2] * p[2]); // div (0,0,z^2/2) = z
        }
    }
    let c = if v > 0.0 {
        [m[0] / v, m[1] / v, m[2] / v]
    } else {
        [0.0; 3]
    };
    (v, c)
}

fn mid(a: V3, b: V3) -> V3 {
    [
        (a[0] + b[0]) / 2.0,
        (a[1] + b[1]) / 2.0,
        (a[2] + b[2]) / 2.0,
    ]
}

/// The part of triangle (a, b, c) below z = 0, as triangles with the same orientation.
fn clip_below(a: V3, b: V3, c: V3) -> Vec<[V3; 3]> {
    let pts = [a, b, c];
    let mut poly: Vec<V3> = Vec::with_capacity(4);
    for k in 0..3 {
        let (p, q) = (pts[k], pts[(k + 1) % 3]);
        if p[2] <= 0.0 {
            poly.push(p);
        }
        if (p[2] < 0.0) != (q[2] < 0.0) && p[2] != q[2] {
            let t = p[2] / (p[2] - q[2]);
            poly.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]), 0.0]);
        }
    }
    (1..poly.len().saturating_sub(1))
        .map(|i| [poly[0], poly[i], poly[i + 1]])
        .collect()
}

/// The floating position: CG height z and pitch (bow up positive) with the CG at x = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floating {
    pub cg_z: f64,
    pub pitch: f64,
    pub volume: f64,
    /// Centre of buoyancy in the domain frame.
    pub buoyancy: V3,
    /// Deepest point of the hull below the water [m, positive].
    pub draft: f64,
    /// Waterline length and beam.
    pub lwl: f64,
    pub bwl: f64,
    /// Aft end of the waterline, x in the domain frame (the transom's immersed edge).
    pub wl_aft_x: f64,
}

fn placed(s: &Surface, cog: V3, z: f64, pitch: f64) -> Surface {
    s.placed(cog, [0.0, 0.0, z], [0.0, pitch, 0.0])
}

/// Waterline extent of a placed surface: points where triangle edges cross z = 0.
fn waterline(s: &Surface) -> (f64, f64, f64) {
    let (mut xlo, mut xhi, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for t in &s.triangles {
        for k in 0..3 {
            let (p, q) = (s.vertices[t[k]], s.vertices[t[(k + 1) % 3]]);
            if (p[2] < 0.0) != (q[2] < 0.0) {
                let f = p[2] / (p[2] - q[2]);
                let x = p[0] + f * (q[0] - p[0]);
                let y = p[1] + f * (q[1] - p[1]);
                xlo = xlo.min(x);
                xhi = xhi.max(x);
                ymax = ymax.max(y.abs());
            }
        }
    }
    (xhi - xlo, 2.0 * ymax, xlo)
}

/// Finds where the body floats: rho V = mass and the centre of buoyancy under the CG.
pub fn float(s: &Surface, cog: V3, mass: f64, rho: f64) -> Result<Floating, String> {
    let target = mass / rho;
    let (lo, hi) = s.bounds();
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    if s.volume() <= target {
        return Err(format!(
            "the body sinks: its whole volume {:.5} m^3 displaces less than its mass {mass} kg needs ({target:.5} m^3)",
            s.volume()
        ));
    }
    // Level bisection on the CG height first (volume falls as the body rises).
    let vol_at = |z: f64, th: f64| submerged(&placed(s, cog, z, th)).0;
    let (mut a, mut b) = (cog[2] - hi[2] - size, cog[2] - lo[2] + size);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if vol_at(m, 0.0) > target {
            a = m
        } else {
            b = m
        }
    }
    let mut z = 0.5 * (a + b);
    let mut th = 0.0f64;
    let resid = |z: f64, th: f64| {
        let (v, c) = submerged(&placed(s, cog, z, th));
        [v / target - 1.0, c[0] / size]
    };
    // Newton on (z, pitch) with a finite-difference Jacobian.
    for _ in 0..60 {
        let r = resid(z, th);
        if r[0].abs() < 1e-12 && r[1].abs() < 1e-12 {
            break;
        }
        let (hz, ht) = (1e-6 * size, 1e-6);
        let rz = resid(z + hz, th);
        let rt = resid(z, th + ht);
        let j = [
            [(rz[0] - r[0]) / hz, (rt[0] - r[0]) / ht],
            [(rz[1] - r[1]) / hz, (rt[1] - r[1]) / ht],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det.abs() < 1e-300 {
            return Err("hydrostatic balance: singular Jacobian".into());
        }
        let dz = (r[0] * j[1][1] - r[1] * j[0][1]) / det;
        let dt = (j[0][0] * r[1] - j[1][0] * r[0]) / det;
        // Damped steps keep the trim within reason on the way.
        let lim = 0.05;
        let f = (lim / dt.abs().max(lim)).min(1.0);
        z -= f * dz;
        th -= f * dt;
    }
    let r = resid(z, th);
    if r[0].abs() > 1e-9 || r[1].abs() > 1e-9 {
        return Err(format!(
            "hydrostatic balance did not converge (residuals {:.2e}, {:.2e})",
            r[0], r[1]
        ));
    }
    let p = placed(s, cog, z, th);
    let (volume, buoyancy) = submerged(&p);
    let (lwl, bwl, wl_aft_x) = waterline(&p);
    let draft = -p.bounds().0[2];
    Ok(Floating {
        cg_z: z,
        pitch: th,
        volume,
        buoyancy,
        draft,
        lwl,
        bwl,
        wl_aft_x,
    })
}

/// Where a point of the STL frame ends up when floating with the CG at `x_cg`.
pub fn place_point(f: &Floating, cog: V3, x_cg: f64, p: V3) -> V3 {
    Mesh::place(p, cog, [x_cg, 0.0, f.cg_z], [0.0, f.pitch, 0.0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use flume_schema::mesh::Mesh;

    fn cube(lo: V3, hi: V3) -> Surface {
        Surface::new(&Mesh::cuboid(lo, hi))
    }

    #[test]
    fn box_floats_at_the_archimedes_draft() {
        // 1 x 0.5 x 0.4 m box of 100 kg: draft 0.2 m, level, buoyancy centre at -0.1 m.
        let s = cube([-0.5, -0.25, 0.0], [0.5, 0.25, 0.4]);
        let f = float(&s, [0.0, 0.0, 0.1], 100.0, 1000.0).unwrap();
        assert!((f.draft - 0.2).abs() < 1e-9, "{f:?}");
        assert!(f.pitch.abs() < 1e-9);
        assert!((f.buoyancy[2] + 0.1).abs() < 1e-9);
        assert!((f.lwl - 1.0).abs() < 1e-9 && (f.bwl - 0.5).abs() < 1e-9);
        // CG aft of the box centre: the box trims until buoyancy sits under the CG.
        let f = float(&s, [0.1, 0.0, 0.1], 100.0, 1000.0).unwrap();
        assert!(f.buoyancy[0].abs() < 1e-9 && (f.volume - 0.1).abs() < 1e-9);
        // Bow (-x) up when the CG moves aft (+x): positive pitch.
        assert!(f.pitch > 0.0, "{f:?}");
    }
}
