//! ParaView preview: legacy VTK, binary (big-endian), POLYDATA with one vertex per particle and
//! kind, body, density, normal and velocity as point data, plus any extra scalar fields
//! (the solver adds pressure).

use crate::particles::{NO_BODY, ParticleSet};
use std::io::{self, Write};

fn f32s(w: &mut dyn Write, it: impl Iterator<Item = f64>) -> io::Result<()> {
    for v in it {
        w.write_all(&(v as f32).to_be_bytes())?;
    }
    writeln!(w)
}

fn i32s(w: &mut dyn Write, it: impl Iterator<Item = i32>) -> io::Result<()> {
    for v in it {
        w.write_all(&v.to_be_bytes())?;
    }
    writeln!(w)
}

pub fn write(set: &ParticleSet, extra: &[(&str, &[f32])], w: &mut dyn Write) -> io::Result<()> {
    let n = set.len();
    writeln!(
        w,
        "# vtk DataFile Version 3.0\nflume particles (dp = {} m, h = {} m)\nBINARY\nDATASET POLYDATA",
        set.dp, set.h
    )?;
    writeln!(w, "POINTS {n} float")?;
    f32s(w, set.position.iter().flat_map(|p| p.iter().copied()))?;
    writeln!(w, "VERTICES {n} {}", 2 * n)?;
    i32s(w, (0..n as i32).flat_map(|i| [1, i]))?;
    writeln!(w, "POINT_DATA {n}")?;
    writeln!(w, "SCALARS kind int 1\nLOOKUP_TABLE default")?;
    i32s(w, set.kind.iter().map(|k| *k as i32))?;
    writeln!(w, "SCALARS body int 1\nLOOKUP_TABLE default")?;
    i32s(
        w,
        set.body
            .iter()
            .map(|&b| if b == NO_BODY { -1 } else { b as i32 }),
    )?;
    writeln!(w, "SCALARS density float 1\nLOOKUP_TABLE default")?;
    f32s(w, set.density.iter().copied())?;
    for (name, values) in extra {
        writeln!(w, "SCALARS {name} float 1\nLOOKUP_TABLE default")?;
        f32s(w, values.iter().map(|&v| v as f64))?;
    }
    writeln!(w, "VECTORS normal float")?;
    f32s(w, set.normal.iter().flat_map(|p| p.iter().copied()))?;
    writeln!(w, "VECTORS velocity float")?;
    f32s(w, set.velocity.iter().flat_map(|p| p.iter().copied()))
}

/// A mesh's open and non-manifold edges (`gencase --defects`) as [`write_lines`].
pub fn write_segments(segments: &[([f64; 3], [f64; 3], u8)], w: &mut dyn Write) -> io::Result<()> {
    write_lines(
        "mesh defects: kind 1 open edge, 2 non-manifold edge",
        segments,
        w,
    )
}

/// Line segments as a legacy ASCII VTK polydata with an integer `kind` per segment, under a
/// one-line `title` that says what the kinds mean.
pub fn write_lines(
    title: &str,
    segments: &[([f64; 3], [f64; 3], u8)],
    w: &mut dyn Write,
) -> io::Result<()> {
    let n = segments.len();
    writeln!(
        w,
        "# vtk DataFile Version 3.0\n{}\nASCII\nDATASET POLYDATA",
        title.replace('\n', " ")
    )?;
    writeln!(w, "POINTS {} double", 2 * n)?;
    for (a, b, _) in segments {
        writeln!(w, "{} {} {}\n{} {} {}", a[0], a[1], a[2], b[0], b[1], b[2])?;
    }
    writeln!(w, "LINES {n} {}", 3 * n)?;
    for i in 0..n {
        writeln!(w, "2 {} {}", 2 * i, 2 * i + 1)?;
    }
    writeln!(w, "CELL_DATA {n}\nSCALARS kind int 1\nLOOKUP_TABLE default")?;
    for (_, _, k) in segments {
        writeln!(w, "{k}")?;
    }
    Ok(())
}

/// A ParaView collection (`.pvd`): each (time, file) a step of one time series, the file's
/// path relative to the collection's folder.
pub fn write_collection(entries: &[(f64, String)], w: &mut dyn Write) -> io::Result<()> {
    writeln!(
        w,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>"
    )?;
    for (t, file) in entries {
        writeln!(
            w,
            "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{file}\"/>"
        )?;
    }
    writeln!(w, "  </Collection>\n</VTKFile>")
}
