//! Scenes for the solver tests, made in memory with gencase's library.

#![allow(dead_code)]

use flume_schema::Case;
use flume_schema::particles::ParticleSet;
use sph::roles::Role;
use sph::solver::Solver;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// What `wavegen CASE -o DIR` leaves for sph: the case's inlet grid as DIR/inlet.bin. Returns
/// the wave (None for a bare current).
pub fn write_inlet_grid(case: &Case, dir: &Path) -> Option<wavegen::theory::LinearWave> {
    let out = wavegen::generate(case).unwrap();
    out.grid
        .expect("the case has an inlet")
        .write_bin(&dir.join("inlet.bin"))
        .unwrap();
    out.wave
}

pub fn case(text: &str) -> Case {
    Case::from_str_at(text, Path::new("test.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// A still tank of water `depth` deep in a box `width` wide (0.1 m in y in 3D) with walls of
/// `method` ("dbc" or "mdbc"); alpha = 0.1 damps the start-up noise of the walls (a still tank
/// has no flow for the viscosity to spoil).
pub fn tank_text(
    dim: u8,
    width: f64,
    depth: f64,
    dp: f64,
    coefh: f64,
    c0: f64,
    method: &str,
) -> String {
    let (y, sides) = if dim == 3 {
        (
            "y = [0.0, 0.1]\n",
            "\"bottom\", \"x_min\", \"x_max\", \"y_min\", \"y_max\"",
        )
    } else {
        ("", "\"bottom\", \"x_min\", \"x_max\"")
    };
    format!(
        "version = 1\nname = \"tank\"\ndimension = {dim}\n[resolution]\ndp = {dp}\ncoefh = {coefh}\n\
         [fluid]\nc0 = {c0}\nalpha = 0.1\n[domain]\nx = [0.0, {width}]\n{y}z = [-{depth}, 0.1]\n\
         [time]\nend = 1.0\n[walls]\nsides = [{sides}]\nmethod = \"{method}\"\n"
    )
}

/// Writes the cuboid [lo, hi] as an ASCII STL, box.stl in `dir`; returns its path.
pub fn box_stl(dir: &Path, lo: [f64; 3], hi: [f64; 3]) -> PathBuf {
    let stl = dir.join("box.stl");
    std::fs::write(
        &stl,
        flume_schema::mesh::Mesh::cuboid(lo, hi).to_ascii_stl(),
    )
    .unwrap();
    stl
}

/// A 3D case: the box 0.2 x 0.12 x 0.12 m (mass 1.44 kg: relative density 0.5) written into
/// `dir`, in a tank 0.5 x 0.32 x 0.2 m deep (mDBC, dp 0.02 m, coefh 1.0), whole or as its y >= 0
/// half on the symmetry plane (the half-width a whole number of dp, so that the whole's lattice
/// is symmetric about y = 0), run to `end`; `body` adds the body's lines (dof, position, ...).
/// The case's text and the STL's path.
pub fn box_in_3d_tank(dir: &Path, half: bool, end: f64, body: &str) -> (String, PathBuf) {
    let stl = box_stl(dir, [-0.1, -0.06, -0.06], [0.1, 0.06, 0.06]);
    let (y0, ymin, sym) = if half {
        (0.0, "", "symmetry_y0 = true\n")
    } else {
        (-0.16, "\"y_min\", ", "")
    };
    let text = format!(
        "version = 1\nname = \"box3\"\ndimension = 3\n{sym}[resolution]\ndp = 0.02\ncoefh = 1.0\n\
         [fluid]\nc0 = 20.0\nalpha = 0.05\n[domain]\nx = [-0.25, 0.25]\ny = [{y0}, 0.16]\nz = [-0.2, 0.1]\n\
         [time]\nend = {end}\n[output]\ngauge_interval = 0.005\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\", {ymin}\"y_max\"]\nmethod = \"mdbc\"\n\
         [[body]]\nname = \"box\"\nstl = \"{}\"\nmass = 1.44\ncog = [0.0, 0.0, 0.0]\n\
         inertia = [0.01, 0.01, 0.01]\n{body}",
        stl.display(),
    );
    (text, stl)
}

/// The particles of a case whose one body is the surface in `stl`.
pub fn particles_with_body(case: &Case, stl: &Path) -> ParticleSet {
    let surface = gencase::load_surface(stl, false).unwrap();
    gencase::scene::build(case, &[surface]).unwrap().particles
}

pub fn particles(case: &Case) -> ParticleSet {
    gencase::scene::build(case, &[]).unwrap().particles
}

/// Runs the scene of `case` from particles `p` with the effects it names (run folder `dir`) until
/// `end` (a blow-up fails the test), on the pool as the binary does; returns the effects.
pub fn run_scene(
    case: &Case,
    p: &ParticleSet,
    dir: &Path,
    end: f64,
) -> Vec<Box<dyn sph::effects::Effect>> {
    let mut s = Solver::new(case, p).unwrap();
    let mut fx = sph::effects::assemble(case, &s, dir).unwrap();
    sph::on_pool(|| {
        while s.time < end {
            s.advance(&mut fx).unwrap_or_else(|b| panic!("{b}"));
        }
    });
    fx
}

/// The header and rows of the table `file` (gauges.csv, body_<name>.csv, ...) an effect wrote.
pub fn table_of(fx: &[Box<dyn sph::effects::Effect>], file: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let tables: Vec<_> = fx.iter().flat_map(|e| e.tables()).collect();
    let t = tables
        .iter()
        .find(|t| t.file == file)
        .unwrap_or_else(|| panic!("no effect writes {file}"));
    (t.header.to_vec(), t.rows.to_vec())
}

/// Runs until `end` (or a blow-up, which fails the test), calling `each` after every step.
pub fn run_until(s: &mut Solver, end: f64, mut each: impl FnMut(&Solver)) {
    while s.time < end {
        s.advance(&mut []).unwrap_or_else(|b| panic!("{b}"));
        each(s);
    }
}

pub fn fluid(s: &Solver) -> impl Iterator<Item = usize> + '_ {
    (0..s.state.len()).filter(|&i| s.state.role[i] == Role::Fluid)
}

pub fn max_speed(s: &Solver) -> f64 {
    fluid(s)
        .map(|i| {
            ((s.state.vx[i].powi(2) + s.state.vy[i].powi(2) + s.state.vz[i].powi(2)) as f64).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Kinetic + potential (from z = 0) + elastic (Tait) energy of the fluid [J or J/m in 2D].
pub fn fluid_energy(s: &Solver, g: f64) -> f64 {
    sph::checks::fluid_energy(s, g, 0.0)
}

/// The case `text` written as `root/file` and two run folders a and b with its particles.
pub fn twin_folders(
    root: &Path,
    file: &str,
    text: &str,
    particles: impl Fn(&Case) -> ParticleSet,
) -> (PathBuf, PathBuf, PathBuf) {
    let case_path = root.join(file);
    std::fs::write(&case_path, text).unwrap();
    let set = particles(&Case::load(&case_path).unwrap());
    let (a, b) = (root.join("a"), root.join("b"));
    for d in [&a, &b] {
        std::fs::create_dir_all(d).unwrap();
        set.write_bin(&d.join("particles.bin")).unwrap();
    }
    (case_path, a, b)
}

/// Fails with the run's messages unless it succeeded.
pub fn ok(run: Output) {
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

pub fn sph(case: &Path, dir: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sph"))
        .arg(case)
        .arg("-o")
        .arg(dir)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

/// A 2D flume `length` long and 0.3 m deep, mDBC bottom (free-slip: no boundary layer, so the
/// current is uniform in theory), inlet and outlet 0.1 m deep, the current u0, no wave.
pub fn current_text(length: f64, dp: f64, u0: f64, end: f64) -> String {
    format!(
        "version = 1\nname = \"current2d\"\ndimension = 2\n[resolution]\ndp = {dp}\ncoefh = 1.5\n\
         [fluid]\nc0 = 20.0\nalpha = 0.01\n[domain]\nx = [0.0, {length}]\nz = [-0.3, 0.1]\n\
         [time]\nend = {end}\n[output]\ngauge_interval = 0.05\n\
         [walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\nfree_slip = [\"bottom\"]\n\
         [current]\nu0 = {u0}\n[inlet]\nlength = 0.1\n[outlet]\nlength = 0.1\n"
    )
}
