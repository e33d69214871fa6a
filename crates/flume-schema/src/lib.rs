//! Shared by every flume stage: the case schema (`case`), the file formats (`binfile`, `inlet`,
//! `csvio`), atomic output (`atomic`), STL meshes (`mesh`) and the paper's reference tables
//! (`reference`). It holds data and contracts only; physics lives in the tools.
//!
//! Conventions (docs/conventions.md): SI units; x from inlet to outlet (current and waves travel
//! towards +x), z up with z = 0 the still water level, y across; the hull's bow points to -x;
//! heave is the vertical displacement of the centre of gravity (up positive); pitch is the
//! rotation about +y with bow up positive, in radians in every file.

// Validation writes `!(a < b)` on purpose: a NaN must fail the check, which `a >= b` would pass.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod atomic;
pub mod binfile;
pub mod body;
pub mod case;
pub mod csvio;
pub mod inlet;
mod locate;
pub mod mesh;
pub mod particles;
pub mod reference;
pub mod vtk;

pub use case::{Case, CaseError};
