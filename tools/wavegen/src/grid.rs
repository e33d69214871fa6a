//! The inlet's space-time grid: the analytic wave sampled where the inlet buffer needs it.

use crate::theory::LinearWave;
use flume_schema::Case;
use flume_schema::inlet::InletGrid;

/// Grid axes of the inlet buffer zone: x over the buffer with one node of margin on each side,
/// z from the flume bottom through z = 0 (always a node, where the free-surface conditions are
/// checked) up to the crest plus two particles, spacing at most dp.
pub fn axes(case: &Case, amplitude: f64) -> (Vec<f64>, Vec<f64>) {
    let inlet = case.inlet.as_ref().expect("caller checks for an inlet");
    let dp = case.resolution.dp;
    let x0 = case.domain.x[0];
    let nx = (inlet.length / dp).ceil().max(1.0) as usize;
    let dx = inlet.length / nx as f64;
    let x: Vec<f64> = (0..=nx + 2).map(|i| x0 + (i as f64 - 1.0) * dx).collect();

    let depth = case.water_depth();
    let nbelow = (depth / dp).ceil().max(1.0) as usize;
    let dz = depth / nbelow as f64;
    let top = (amplitude + 2.0 * dp).min(case.domain.z[1]);
    let nabove = (top / dz).ceil().max(1.0) as usize;
    let z: Vec<f64> = (0..=nbelow + nabove)
        .map(|j| {
            if j == nbelow {
                0.0
            } else {
                -depth + j as f64 * dz
            }
        })
        .collect();
    (x, z)
}

/// Samples the wave (or the bare current when `wave` is None) over one encounter period.
pub fn sample(case: &Case, wave: Option<&LinearWave>) -> InletGrid {
    let u0 = case.current_u0();
    let amplitude = wave.map_or(0.0, |w| w.amplitude);
    let (x, z) = axes(case, amplitude);
    // A steady current needs a single time sample; the period is then arbitrary.
    let (period, nt) = match wave {
        Some(w) => (w.period_enc(), case.inlet.as_ref().expect("inlet").grid_nt),
        None => (1.0, 1),
    };
    let (nx, nz) = (x.len(), z.len());
    let mut g = InletGrid {
        period,
        nt,
        eta: vec![0.0; nt * nx],
        u: vec![u0; nt * nx * nz],
        w: vec![0.0; nt * nx * nz],
        x,
        z,
    };
    if let Some(wv) = wave {
        for k in 0..nt {
            let t = k as f64 * period / nt as f64;
            for i in 0..nx {
                let xi = g.x[i];
                let e = g.idx_eta(k, i);
                g.eta[e] = wv.eta(xi, t);
                for j in 0..nz {
                    let n = g.idx(k, i, j);
                    g.u[n] = wv.u(xi, g.z[j], t);
                    g.w[n] = wv.w(xi, g.z[j], t);
                }
            }
        }
    }
    g
}
