//! Periodic y (the paper's flume: the water beyond one side is the water inside the other), the
//! symmetry plane y = 0 (the case holds the y >= 0 half of a symmetric scene) and a mirror plane
//! at the domain's y_max (`mirror_y_max`: with the symmetry plane, a channel between two mirrors,
//! which is the paper's periodic flume for a scene symmetric about its centre plane). All are
//! images of the particles seen by the neighbour search, not particles: a block whose support
//! reaches past a side also searches the image of its bounding box there, and each candidate
//! found through it is seen transformed,
//!
//! ```text
//! periodic, past y1:   y' = y + L      (L = y1 - y0; past y0: y - L), v' = v
//! mirror at y = p:     y' = 2p - y,    vy' = -vy (x, z and their velocities kept)
//! ```
//!
//! so a pair across the seam or the plane gets exactly the terms it would get with the image
//! standing there (pressure, viscosity, continuity, diffusion, mDBC's ghost sums): a mirrored
//! neighbour pushes back as a free-slip wall, with no layer of wall particles. After each step the
//! fluid phase that crossed is put back: periodic, y wrapped into [y0, y1); symmetry, y and vy
//! mirrored. Bodies are not wrapped (the rigid-body effect places them); with symmetry a body
//! is its y >= 0 half (gencase cuts it) and its loads are doubled (effects/rigid_body.rs).
//!
//! The pair loop works on positions relative to the grid's corner, so the images are kept in
//! those coordinates (f32, as the loop's).

use flume_schema::Case;

/// How a candidate range is seen: y' = sy y + oy, vy' = sy vy (relative coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Image {
    pub sy: f32,
    pub oy: f32,
}

impl Image {
    pub const IDENTITY: Image = Image { sy: 1.0, oy: 0.0 };
}

/// A box to search, [lo, hi] (relative coordinates), and the image its candidates are seen through.
pub type SearchBox = ([f32; 3], [f32; 3], Image);

/// The scene's y boundary as the neighbour search sees it (relative coordinates).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum YImages {
    /// Walls or nothing: no images.
    #[default]
    None,
    /// Period [y0, y0 + length).
    Periodic { y0: f32, length: f32 },
    /// Mirror planes at y = lo and y = hi (an absent one at -inf or +inf).
    Mirror { lo: f32, hi: f32 },
}

/// Absolute y bounds of the same (the state's coordinates), for the wrap after each step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum YBoundary {
    #[default]
    None,
    Periodic {
        y0: f64,
        y1: f64,
    },
    /// Mirror planes at y = lo and y = hi (an absent one at -inf or +inf).
    Mirror {
        lo: f64,
        hi: f64,
    },
}

impl YBoundary {
    /// The case's: periodic over its domain's y, or the plane y = 0 and or y_max; none in 2D.
    pub fn of(case: &Case, dim3: bool) -> YBoundary {
        match case.domain.y {
            Some([y0, y1]) if dim3 && case.periodic_y => YBoundary::Periodic { y0, y1 },
            Some([_, y1]) if dim3 && (case.symmetry_y0 || case.mirror_y_max) => YBoundary::Mirror {
                lo: if case.symmetry_y0 {
                    0.0
                } else {
                    f64::NEG_INFINITY
                },
                hi: if case.mirror_y_max { y1 } else { f64::INFINITY },
            },
            _ => YBoundary::None,
        }
    }

    /// The same, relative to a grid corner at y = `lo`.
    pub fn relative(self, lo: f64) -> YImages {
        match self {
            YBoundary::None => YImages::None,
            YBoundary::Periodic { y0, y1 } => YImages::Periodic {
                y0: (y0 - lo) as f32,
                length: (y1 - y0) as f32,
            },
            YBoundary::Mirror { lo: a, hi: b } => YImages::Mirror {
                lo: (a - lo) as f32,
                hi: (b - lo) as f32,
            },
        }
    }

    /// A particle's y and those of its images (for the samplers that sum over particles
    /// directly, as the gauges do): itself, then up to two images.
    #[inline]
    pub fn copies(self, y: f64) -> ([f64; 3], usize) {
        match self {
            YBoundary::None => ([y; 3], 1),
            YBoundary::Periodic { y0, y1 } => ([y, y - (y1 - y0), y + (y1 - y0)], 3),
            YBoundary::Mirror { lo, hi } => {
                let mut out = [y; 3];
                let mut n = 1;
                for p in [lo, hi] {
                    if p.is_finite() {
                        out[n] = 2.0 * p - y;
                        n += 1;
                    }
                }
                (out, n)
            }
        }
    }

    /// Puts a fluid-phase particle that crossed back: (y, vy) after the step. True where it
    /// was mirrored (its vy turned).
    #[inline]
    pub fn put_back(self, y: &mut f64, vy: &mut f32) -> bool {
        match self {
            YBoundary::None => false,
            YBoundary::Periodic { y0, y1 } => {
                let l = y1 - y0;
                if *y < y0 || *y >= y1 {
                    *y -= l * ((*y - y0) / l).floor();
                    // Rounding can land exactly on y1.
                    if *y >= y1 {
                        *y = y0;
                    }
                }
                false
            }
            YBoundary::Mirror { lo, hi } => {
                if *y < lo {
                    *y = 2.0 * lo - *y;
                    *vy = -*vy;
                    true
                } else if *y > hi {
                    *y = 2.0 * hi - *y;
                    *vy = -*vy;
                    true
                } else {
                    false
                }
            }
        }
    }
}

impl YImages {
    /// The boxes to search for the box [lo, hi] with a support `support`: the box itself, then
    /// the image of it through each side its support reaches past, each with the image its
    /// candidates are seen through. At most three (a period narrower than box plus two
    /// supports would need more: `Solver::new` refuses it).
    #[inline(always)]
    pub fn boxes(self, lo: [f32; 3], hi: [f32; 3], support: f32) -> ([SearchBox; 3], usize) {
        let mut out = [(lo, hi, Image::IDENTITY); 3];
        let mut n = 1;
        match self {
            YImages::None => {}
            YImages::Periodic { y0, length } => {
                // Past y0, the candidates near y1 are seen L lower: search the box L higher.
                if lo[1] - support < y0 {
                    let (mut a, mut b) = (lo, hi);
                    a[1] += length;
                    b[1] += length;
                    out[n] = (
                        a,
                        b,
                        Image {
                            sy: 1.0,
                            oy: -length,
                        },
                    );
                    n += 1;
                }
                if hi[1] + support >= y0 + length {
                    let (mut a, mut b) = (lo, hi);
                    a[1] -= length;
                    b[1] -= length;
                    out[n] = (
                        a,
                        b,
                        Image {
                            sy: 1.0,
                            oy: length,
                        },
                    );
                    n += 1;
                }
            }
            YImages::Mirror { lo: p0, hi: p1 } => {
                // Past a plane p, the candidates are seen mirrored, y' = 2p - y: search the
                // box's mirror image.
                for (near, p) in [(lo[1] - support < p0, p0), (hi[1] + support > p1, p1)] {
                    if near {
                        let (mut a, mut b) = (lo, hi);
                        a[1] = 2.0 * p - hi[1];
                        b[1] = 2.0 * p - lo[1];
                        out[n] = (
                            a,
                            b,
                            Image {
                                sy: -1.0,
                                oy: 2.0 * p,
                            },
                        );
                        n += 1;
                    }
                }
            }
        }
        (out, n)
    }
}
