//! The quintic Wendland kernel (Wendland 1995), support 2h:
//!   W(q) = alpha_D (1 - q/2)^4 (2q + 1),  q = r / h,
//! alpha_2 = 7 / (4 pi h^2), alpha_3 = 21 / (16 pi h^3). Its gradient is
//!   grad_a W_ab = F(q) r_ab,  F(q) = -5 alpha_D / h^2 (1 - q/2)^3,
//! so the pair loops need one polynomial and no square root beyond r itself.

use std::f64::consts::PI;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wendland {
    pub h: f64,
    pub dim: usize,
    alpha: f64,
}

impl Wendland {
    pub fn new(h: f64, dim: usize) -> Wendland {
        let alpha = match dim {
            2 => 7.0 / (4.0 * PI * h * h),
            3 => 21.0 / (16.0 * PI * h * h * h),
            _ => panic!("dimension {dim}"),
        };
        Wendland { h, dim, alpha }
    }
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }
    pub fn w(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        self.alpha * t * t * t * t * (2.0 * q + 1.0)
    }
    /// F(q) with grad W = F r_vec.
    pub fn f(&self, r: f64) -> f64 {
        let q = r / self.h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        -5.0 * self.alpha / (self.h * self.h) * t * t * t
    }
    /// The constant -5 alpha_D / h^2 of F, for the f32 pair loops.
    pub fn f_factor(&self) -> f64 {
        -5.0 * self.alpha / (self.h * self.h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sums over a regular lattice of spacing dp around a point, in 2D or 3D, for h = ratio dp.
    fn lattice_sums(dim: usize, ratio: f64, offset: [f64; 3]) -> (f64, [f64; 3], [[f64; 3]; 3]) {
        let dp = 0.01;
        let h = ratio * dp;
        let k = Wendland::new(h, dim);
        let n = (2.0 * h / dp).ceil() as i64 + 1;
        let vol = dp.powi(dim as i32);
        let (mut s, mut g, mut m) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
        let zr = if dim == 3 { -n..=n } else { 0..=0 };
        for i in -n..=n {
            for j in -n..=n {
                for l in zr.clone() {
                    // r_ab = r_a - r_b with a at the offset point and b on the lattice.
                    let rb = [i as f64 * dp, j as f64 * dp, l as f64 * dp];
                    let rab = [offset[0] - rb[0], offset[1] - rb[1], offset[2] - rb[2]];
                    let r = (rab[0] * rab[0] + rab[1] * rab[1] + rab[2] * rab[2]).sqrt();
                    s += vol * k.w(r);
                    let f = k.f(r);
                    for a in 0..3 {
                        g[a] += vol * f * rab[a];
                        for b in 0..3 {
                            // sum V_b (r_b - r_a) x grad_a W_ab = I: the gradient of r is exact.
                            m[a][b] += vol * (-rab[a]) * f * rab[b];
                        }
                    }
                }
            }
        }
        (s, g, m)
    }

    /// Largest deviation of the lattice sums from 1 (normalisation) and I (gradient of r), and of
    /// the gradient sum from 0, on a node and at an off-lattice point.
    fn lattice_error(dim: usize, ratio: f64) -> f64 {
        let mut worst = 0.0f64;
        for off in [
            [0.0; 3],
            [0.0031, 0.0017, if dim == 3 { 0.0023 } else { 0.0 }],
        ] {
            let (s, g, m) = lattice_sums(dim, ratio, off);
            worst = worst.max((s - 1.0).abs());
            for a in 0..dim {
                worst = worst.max(g[a].abs() * 0.01); // times dp: dimensionless
                for b in 0..dim {
                    worst = worst.max((m[a][b] - if a == b { 1.0 } else { 0.0 }).abs());
                }
            }
        }
        worst
    }

    #[test]
    fn normalisation_and_gradient_consistency_on_a_lattice() {
        // At the paper's resolution, coefh 1.5 in 3D (h / dp = 1.5 sqrt(3) = 2.6), the lattice sums
        // of the kernel and of its gradient are exact to 1e-3 in 2D and 3D.
        for dim in [2, 3] {
            let e = lattice_error(dim, 1.5 * 3f64.sqrt());
            assert!(e < 1e-3, "{dim}D, h/dp = 2.6: {e:.2e}");
        }
        // Coarser kernels (coefh 1.0 to 1.5 in either dimension) are within 2 %, improving as h / dp
        // grows (docs/solver.md lists the figures).
        for dim in [2, 3] {
            let mut last = f64::INFINITY;
            for coefh in [1.0, 1.2, 1.5] {
                let e = lattice_error(dim, coefh * (dim as f64).sqrt());
                assert!(e < 2e-2 && e < last, "{dim}D coefh {coefh}: {e:.2e}");
                last = e;
            }
        }
    }

    #[test]
    fn kernel_integrates_to_one_and_f_is_the_derivative() {
        for dim in [2, 3] {
            let k = Wendland::new(0.013, dim);
            // The radial integral over the support, 2 pi r dr in 2D and 4 pi r^2 dr in 3D,
            // by Simpson's rule on 2000 intervals (exact to 1e-12 for this polynomial).
            let m = 2000;
            let step = 2.0 * k.h / m as f64;
            let shell = |r: f64| {
                if dim == 2 {
                    2.0 * PI * r
                } else {
                    4.0 * PI * r * r
                }
            };
            let integral: f64 = (0..=m)
                .map(|i| {
                    let r = i as f64 * step;
                    let wgt = if i == 0 || i == m {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    wgt * shell(r) * k.w(r)
                })
                .sum::<f64>()
                * step
                / 3.0;
            assert!((integral - 1.0).abs() < 1e-9, "{dim}D: {integral}");
            let e = 1e-7;
            for r in [0.001, 0.005, 0.01, 0.02] {
                let dw = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                assert!((dw - k.f(r) * r).abs() < 1e-6 * k.w(0.0) / k.h);
            }
            assert_eq!(k.w(2.0 * k.h), 0.0);
        }
    }
}
