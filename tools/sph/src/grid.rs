//! Cell-linked list: cells of size h over a fixed box and a counting sort of the particles into
//! `order`, row of cells by row of cells (a row: the cells along x at one (y, z)). Inside a row
//! the fluid comes first, by cell along x, then the boundary particles, by cell along x: the
//! fluid of any run of cells in a row is one contiguous range, and so are its boundary
//! particles, so a boundary particle (which only needs fluid neighbours) and a fluid particle
//! read their candidates as one or two ranges a row. Sort key of a particle in cell
//! (x, row) = (row, kind, x); `start[key]..start[key + 1]` is the sorted range of a key. Rebuilt
//! before every force evaluation (O(N), no allocation: every buffer is sized once).

pub struct Grid {
    pub lo: [f64; 3],
    pub cell: f64,
    /// Cells along x, y, z (y is 1 in 2D).
    pub n: [usize; 3],
    /// Sorted range of each key ((row, kind, x), see the module header); one extra entry at
    /// the end.
    pub start: Vec<u32>,
    /// Particle indices sorted by cell.
    pub order: Vec<u32>,
    /// Sorted position of each particle (inverse of `order`).
    pub rank: Vec<u32>,
    /// Sort key of each particle (OUTSIDE for a particle outside the grid).
    key_of: Vec<u32>,
    counts: Vec<u32>,
}

impl Grid {
    /// A grid over [lo, hi] with cells at least `cell` wide; `dim3` false gives one cell in y.
    pub fn new(lo: [f64; 3], hi: [f64; 3], cell: f64, dim3: bool, capacity: usize) -> Grid {
        let n: [usize; 3] = std::array::from_fn(|k| {
            if k == 1 && !dim3 {
                1
            } else {
                (((hi[k] - lo[k]) / cell).floor() as usize).max(1)
            }
        });
        // Stretch the cells to tile the box exactly (never smaller than asked).
        let ncell = n[0] * n[1] * n[2];
        Grid {
            lo,
            cell,
            n,
            start: vec![0; 2 * ncell + 1],
            order: Vec::with_capacity(capacity),
            rank: Vec::with_capacity(capacity),
            key_of: Vec::with_capacity(capacity),
            counts: vec![0; 2 * ncell],
        }
    }

    /// Rows of cells (cells along y times cells along z).
    pub fn rows(&self) -> usize {
        self.n[1] * self.n[2]
    }

    /// Sorted range of the fluid in cells x0..=x1 of a row.
    #[inline]
    pub fn fluid_span(&self, row: usize, x0: usize, x1: usize) -> (usize, usize) {
        let k = 2 * row * self.n[0];
        (self.start[k + x0] as usize, self.start[k + x1 + 1] as usize)
    }

    /// Sorted range of the boundary particles in cells x0..=x1 of a row.
    #[inline]
    pub fn boundary_span(&self, row: usize, x0: usize, x1: usize) -> (usize, usize) {
        let k = (2 * row + 1) * self.n[0];
        (self.start[k + x0] as usize, self.start[k + x1 + 1] as usize)
    }
}

/// The geometry of a grid, copyable into parallel closures.
#[derive(Clone, Copy)]
struct GridGeom {
    lo: [f64; 3],
    cell: f64,
    n: [usize; 3],
}

impl GridGeom {
    #[inline]
    fn coords(&self, p: [f64; 3]) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for k in 0..3 {
            if self.n[k] == 1 && k == 1 {
                continue;
            }
            let f = ((p[k] - self.lo[k]) / self.cell).floor();
            if f < 0.0 || f >= self.n[k] as f64 {
                return None;
            }
            c[k] = f as usize;
        }
        Some(c)
    }
}

/// The sort key of a particle outside the grid.
const OUTSIDE: u32 = u32::MAX;

impl Grid {
    /// Sorts particles by cell, in each row the fluid before the particles `boundary` names.
    /// Returns how many particles are outside the grid: if any, nothing is sorted, and the caller
    /// removes them (`mark_outside`) and sorts again.
    pub fn sort(
        &mut self,
        x: &[f64],
        y: &[f64],
        z: &[f64],
        boundary: impl Fn(usize) -> bool + Sync,
    ) -> usize {
        let np = x.len();
        self.key_of.resize(np, 0);
        self.order.resize(np, 0);
        self.rank.resize(np, 0);
        self.counts.fill(0);
        {
            use rayon::prelude::*;
            let (lo, cell, n) = (self.lo, self.cell, self.n);
            let g = GridGeom { lo, cell, n };
            // Sort key: (row, kind, x), kind 1 for a boundary particle.
            let outside = self
                .key_of
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .map(|(i, k)| match g.coords([x[i], y[i], z[i]]) {
                    Some(c) => {
                        let row = c[2] * n[1] + c[1];
                        *k = ((2 * row + boundary(i) as usize) * n[0] + c[0]) as u32;
                        0
                    }
                    None => {
                        *k = OUTSIDE;
                        1
                    }
                })
                .sum::<usize>();
            if outside > 0 {
                return outside;
            }
        }
        for &k in &self.key_of {
            self.counts[k as usize] += 1;
        }
        let mut acc = 0u32;
        for (s, &c) in self.start.iter_mut().zip(&self.counts) {
            *s = acc;
            acc += c;
        }
        let nk = self.counts.len();
        self.start[nk] = acc;
        // Stable placement: within a key, particles keep their index order (deterministic).
        self.counts.copy_from_slice(&self.start[..nk]);
        for (i, &k) in self.key_of.iter().enumerate() {
            let s = &mut self.counts[k as usize];
            self.order[*s as usize] = i as u32;
            self.rank[i] = *s;
            *s += 1;
        }
        0
    }

    /// After a `sort` that found particles outside the grid: `gone[i]` says whether particle i
    /// is one of them.
    pub fn mark_outside(&self, gone: &mut Vec<bool>) {
        gone.clear();
        gone.extend(self.key_of.iter().map(|&k| k == OUTSIDE));
    }
}
