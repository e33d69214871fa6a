//! Cell-linked list: cells of size h over a fixed box and a counting sort of the particles into
//! `order`, row of cells by row of cells (a row: the cells along x at one (y, z)). Inside a row
//! the particles go by class (one class per role present, fluid phase first, roles.rs), and
//! inside a class by cell along x: the particles of one class in any run of cells along a row
//! are one contiguous range. Sort key of a particle of class c in cell (x, row) =
//! (row, c, x); `start[key]..start[key + 1]` is the sorted range of a key.
//!
//! A particle outside the grid is not lost mid-step: it gets the last key, after every cell, so
//! it is nobody's candidate and in no block, and the solver removes it between steps
//! (`Solver::apply_changes`). Rebuilt before every force evaluation (O(N), no allocation: every
//! buffer is sized once).

use crate::roles::{Classes, Role};
use crate::y_images::YImages;

pub struct Grid {
    pub lo: [f64; 3],
    /// The far corner, lo + n cell.
    pub hi: [f64; 3],
    pub cell: f64,
    /// Cells along x, y, z (y is 1 in 2D).
    pub n: [usize; 3],
    pub classes: Classes,
    /// Periodic or mirror images across the y sides, relative to `lo` (y_images.rs).
    pub y_images: YImages,
    /// Sorted range of each key ((row, class, x), see the module header), then of the particles
    /// outside the grid; one extra entry at the end.
    pub start: Vec<u32>,
    /// Particle indices sorted by cell.
    pub order: Vec<u32>,
    /// Sorted position of each particle (inverse of `order`).
    pub rank: Vec<u32>,
    /// Sort key of each particle.
    key_of: Vec<u32>,
    counts: Vec<u32>,
}

impl Grid {
    /// A grid over [lo, hi] with cells at least `cell` wide; `dim3` false gives one cell in y.
    pub fn new(
        lo: [f64; 3],
        hi: [f64; 3],
        cell: f64,
        dim3: bool,
        classes: Classes,
        capacity: usize,
    ) -> Grid {
        let n: [usize; 3] = std::array::from_fn(|k| {
            if k == 1 && !dim3 {
                1
            } else {
                (((hi[k] - lo[k]) / cell).floor() as usize).max(1)
            }
        });
        let mut g = Grid {
            lo,
            hi: std::array::from_fn(|k| lo[k] + n[k] as f64 * cell),
            cell,
            n,
            classes,
            y_images: YImages::None,
            start: Vec::new(),
            order: Vec::with_capacity(capacity),
            rank: Vec::with_capacity(capacity),
            key_of: Vec::with_capacity(capacity),
            counts: Vec::new(),
        };
        g.set_classes(classes);
        g
    }

    /// Changes the sort classes (a role appeared); the next sort uses them.
    pub fn set_classes(&mut self, classes: Classes) {
        self.classes = classes;
        let buckets = classes.count * self.cells() + 1;
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        self.counts.clear();
        self.counts.resize(buckets, 0);
    }

    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Rows of cells (cells along y times cells along z).
    pub fn rows(&self) -> usize {
        self.n[1] * self.n[2]
    }

    /// Sorted range of the particles of class `class` in cells x0..=x1 of a row.
    #[inline]
    pub fn span(&self, row: usize, class: usize, x0: usize, x1: usize) -> (usize, usize) {
        let k = (row * self.classes.count + class) * self.n[0];
        (self.start[k + x0] as usize, self.start[k + x1 + 1] as usize)
    }

    /// Particles inside the grid at the last sort: sorted positions 0..inside(); those outside
    /// follow.
    #[inline]
    pub fn inside(&self) -> usize {
        self.start[self.classes.count * self.cells()] as usize
    }

    /// Whether a position is inside the grid (and so gets a cell in the sort).
    #[inline]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        self.geom().contains(p)
    }

    fn geom(&self) -> GridGeom {
        GridGeom {
            lo: self.lo,
            hi: self.hi,
            cell: self.cell,
            n: self.n,
        }
    }
}

/// The geometry of a grid, copyable into parallel closures.
#[derive(Clone, Copy)]
struct GridGeom {
    lo: [f64; 3],
    hi: [f64; 3],
    cell: f64,
    n: [usize; 3],
}

impl GridGeom {
    /// lo <= p < hi on every axis (y only in 3D); a NaN is outside.
    #[inline]
    fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|k| (k == 1 && self.n[1] == 1) || (p[k] >= self.lo[k] && p[k] < self.hi[k]))
    }

    /// The cell of a position, None outside: exactly the positions `contains` accepts.
    #[inline]
    fn coords(&self, p: [f64; 3]) -> Option<[usize; 3]> {
        if !self.contains(p) {
            return None;
        }
        Some(std::array::from_fn(|k| {
            if k == 1 && self.n[1] == 1 {
                0
            } else {
                // Rounding can put a position just below hi into cell n: clamp it.
                (((p[k] - self.lo[k]) / self.cell).floor() as usize).min(self.n[k] - 1)
            }
        }))
    }
}

impl Grid {
    /// Sorts the particles by (row, class, cell along x); particles outside the grid go last.
    /// Returns how many are outside.
    pub fn sort(&mut self, x: &[f64], y: &[f64], z: &[f64], role: &[Role]) -> usize {
        let np = x.len();
        self.key_of.resize(np, 0);
        self.order.resize(np, 0);
        self.rank.resize(np, 0);
        self.counts.fill(0);
        let outside_key = (self.classes.count * self.cells()) as u32;
        {
            use rayon::prelude::*;
            let g = self.geom();
            let (n, classes) = (self.n, self.classes);
            self.key_of
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(i, k)| {
                    *k = match g.coords([x[i], y[i], z[i]]) {
                        Some(c) => {
                            let row = c[2] * n[1] + c[1];
                            let class = classes.of_role[role[i] as usize] as usize;
                            assert!(classes.has(role[i]), "{:?} has no sort class", role[i]);
                            ((row * classes.count + class) * n[0] + c[0]) as u32
                        }
                        None => outside_key,
                    }
                });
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
        np - self.inside()
    }

    /// After the state was permuted into this grid's order (new particle s is old particle
    /// order[s]): the order becomes the identity and the ranges stay valid, so the evaluation
    /// that follows need not sort again.
    pub fn permuted(&mut self) {
        for (k, (o, r)) in self.order.iter_mut().zip(self.rank.iter_mut()).enumerate() {
            *o = k as u32;
            *r = k as u32;
        }
    }
}
