//! Cell-linked list: cells of size 2h over a fixed box and a counting sort of the particles by
//! cell into `order`; inside a cell the fluid comes first and the boundary particles after it, so
//! that a boundary particle, which only needs fluid neighbours, reads them as one range per cell.
//! `start[2c]..start[2c + 2]` is the sorted range of cell c and `start[2c + 1]` the first boundary
//! particle in it. Rebuilt before every force evaluation (O(N), no allocation: every buffer is
//! sized once).

pub struct Grid {
    pub lo: [f64; 3],
    pub cell: f64,
    /// Cells along x, y, z (y is 1 in 2D).
    pub n: [usize; 3],
    /// Sorted range of each cell and of its fluid part: cell c is `start[2c]..start[2c + 2]`,
    /// its fluid `start[2c]..start[2c + 1]`; one extra entry at the end.
    pub start: Vec<u32>,
    /// Particle indices sorted by cell.
    pub order: Vec<u32>,
    /// Sorted position of each particle (inverse of `order`).
    pub rank: Vec<u32>,
    /// Cell of each particle.
    pub cell_of: Vec<u32>,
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
            cell_of: Vec::with_capacity(capacity),
            counts: vec![0; 2 * ncell],
        }
    }

    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Sorted range of cell c.
    #[inline]
    pub fn cell_range(&self, c: usize) -> (usize, usize) {
        (self.start[2 * c] as usize, self.start[2 * c + 2] as usize)
    }

    /// Sorted range of the fluid in cell c.
    #[inline]
    pub fn fluid_range(&self, c: usize) -> (usize, usize) {
        (self.start[2 * c] as usize, self.start[2 * c + 1] as usize)
    }

    /// Sorted range of the cells first..=last (consecutive indices).
    #[inline]
    pub fn cells_range(&self, first: usize, last: usize) -> (usize, usize) {
        (
            self.start[2 * first] as usize,
            self.start[2 * last + 2] as usize,
        )
    }

    /// Cell coordinates of a point, or None outside the grid.
    #[inline]
    pub fn coords(&self, p: [f64; 3]) -> Option<[usize; 3]> {
        GridGeom {
            lo: self.lo,
            cell: self.cell,
            n: self.n,
        }
        .coords(p)
    }

    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        GridGeom {
            lo: self.lo,
            cell: self.cell,
            n: self.n,
        }
        .index(c)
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

    #[inline]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }
}

impl Grid {
    /// Sorts particles by cell, fluid before the particles `boundary` names in each cell. Every
    /// position must be inside the grid (the caller removes the ones that are not first).
    pub fn sort(
        &mut self,
        x: &[f64],
        y: &[f64],
        z: &[f64],
        boundary: impl Fn(usize) -> bool + Sync,
    ) {
        let np = x.len();
        self.cell_of.resize(np, 0);
        self.order.resize(np, 0);
        self.rank.resize(np, 0);
        self.counts.iter_mut().for_each(|c| *c = 0);
        {
            use rayon::prelude::*;
            let (lo, cell, n) = (self.lo, self.cell, self.n);
            let g = GridGeom { lo, cell, n };
            self.cell_of
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(i, c)| {
                    *c = g.index(
                        g.coords([x[i], y[i], z[i]])
                            .expect("particle outside the grid"),
                    ) as u32;
                });
        }
        // Sort key: 2 cell + (1 for a boundary particle).
        let key = |i: usize| 2 * self.cell_of[i] as usize + boundary(i) as usize;
        for i in 0..np {
            self.counts[key(i)] += 1;
        }
        let mut acc = 0u32;
        for c in 0..self.counts.len() {
            self.start[c] = acc;
            acc += self.counts[c];
        }
        self.start[self.counts.len()] = acc;
        // Stable placement: within a cell, particles keep their index order (deterministic).
        let nc = self.counts.len();
        self.counts.copy_from_slice(&self.start[..nc]);
        for i in 0..np {
            let c = key(i);
            let s = self.counts[c];
            self.order[s as usize] = i as u32;
            self.rank[i] = s;
            self.counts[c] += 1;
        }
    }
}
