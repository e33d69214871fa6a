//! gencase: the particles of a scene from its case file and hull STL, and the default hull.
//!
//! `gencase CASE.toml -o DIR` writes DIR/particles.bin, DIR/particles.vtk and DIR/summary.csv;
//! `gencase hull -o FILE.stl` writes the parametric planing hull fitted to Table 1.

pub mod geom;
pub mod hull;
pub mod hydrostatics;
pub mod inside;
pub mod near_field;
pub mod refine;
pub mod scene;
pub mod section;
pub mod surface;

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::atomic::write_atomic;
use flume_schema::csvio::Quantities;
use flume_schema::mesh::Mesh;
use flume_schema::particles::{ParticleKind, ParticleSet};
use std::path::{Path, PathBuf};
use std::time::Instant;
use surface::Surface;

/// gencase: particles from a case's domain and hull, and the default planing hull.
///
/// gencase CASE.toml -o DIR writes
///   DIR/particles.bin  every particle at t = 0 (docs/formats.md), fluid on a lattice at spacing
///                      dp with hydrostatic density, wall layers completing the kernel support,
///                      body particles inside each hull's STL with surface points and normals;
///   DIR/particles.vtk  a ParaView preview with kind, body, density, normal, velocity;
///   DIR/summary.csv    counts per kind, dp, h, domain, mesh and particle volume of each body,
///                      where the still water's top row ends (z = 0 only where the depth
///                      is a whole number of dp: a note says so otherwise) and the time taken.
/// A case with [refine] (two resolutions, docs/solver.md) has two levels: particles.bin holds
/// the coarse one (fluid outside the box, its buffer inside), particles_fine.bin and
/// particles_fine.vtk the fine one at dp / ratio (fluid inside the box, its buffer outside,
/// the bodies), and summary.csv the fine level's rows again, prefixed fine_.
/// The STL must be a closed mesh: open edges are reported with where they are and refused unless
/// --allow-open; triangles oriented against their neighbours are turned and degenerate ones
/// dropped, with counts.
///
/// gencase hull -o FILE.stl writes the default hull (docs/default_hull.md) and reports how it
/// floats. gencase near-field CASE... -o DIR writes the near-field flume of seakeeping cases
/// (docs/near_field.md). gencase --dump FILE prints a particle file as CSV.
#[derive(Debug, clap::Parser)]
#[command(
    version,
    about,
    long_about,
    verbatim_doc_comment,
    args_conflicts_with_subcommands = true
)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Case file (TOML).
    #[arg(required_unless_present = "dump")]
    pub case: Option<PathBuf>,
    /// Output folder (created if missing).
    #[arg(short, long, default_value = ".")]
    pub output: PathBuf,
    /// Override the case's particle spacing dp [m].
    #[arg(long)]
    pub dp: Option<f64>,
    /// Override the case's coefh (h = coefh sqrt(D) dp).
    #[arg(long)]
    pub coefh: Option<f64>,
    /// Particleise an open STL anyway (the generalised winding number bridges small gaps).
    #[arg(long)]
    pub allow_open: bool,
    /// Skip the VTK preview.
    #[arg(long)]
    pub no_vtk: bool,
    /// Weld every body's vertices closer than this [m] (overrides each body's `weld`; by
    /// default only vertices of equal value are one, +0 and -0 included).
    #[arg(long, value_name = "METRES")]
    pub weld: Option<f64>,
    /// Write each body's open and non-manifold edges as VTK lines, DIR/defects_<body>.vtk (kind 1
    /// open, 2 non-manifold), to look at in ParaView beside the STL.
    #[arg(long)]
    pub defects: bool,
    /// How a 3D body's points are found inside its mesh: crossings along the lattice's rows
    /// (fast on fine meshes) or the winding number at every point (points x triangles); the
    /// particles are the same.
    #[arg(long, value_enum, default_value_t = scene::InsideTest::Rows)]
    pub inside: scene::InsideTest,
    /// Print a particle file (particles.bin or .csv) as CSV on standard output.
    #[arg(long, value_name = "FILE", conflicts_with = "case")]
    pub dump: Option<PathBuf>,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Write the default parametric hard-chine planing hull fitted to Table 1 as a binary STL.
    Hull {
        /// Output STL file.
        #[arg(short, long, default_value = "c2s_parametric.stl")]
        output: PathBuf,
        /// Split every triangle into N x N (the same hull, N^2 times the triangles: a CAD
        /// export's size, for the inside test's cost; docs/performance.md).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=40))]
        subdivide: u32,
    },
    /// Write the near-field flume of seakeeping cases: one box around the hull at rest, sized
    /// by each source case's [near_field] multiples (docs/near_field.md) for all the cases
    /// given (the longest wave sets the depth), as DIR/<case>.toml, ordinary cases for gencase,
    /// wavegen and sph. The hull keeps its attitude; its STL path is made relative to DIR.
    #[command(verbatim_doc_comment)]
    NearField {
        /// The source cases (the paper's flume: their hull, wave, current and fluid).
        #[arg(required = true)]
        cases: Vec<PathBuf>,
        /// Output folder for the near-field cases (created if missing).
        #[arg(short, long)]
        output: PathBuf,
        /// Particle spacing of the near field [m] (default: the first case's).
        #[arg(long)]
        dp: Option<f64>,
        /// coefh of the near field (default: the first case's).
        #[arg(long)]
        coefh: Option<f64>,
        /// The flume without its hull (the undisturbed-flume check), as DIR/<case>_nohull.toml:
        /// gauges at the bow's, the CG's and the transom's x on the centre plane and the
        /// current under the CG at the keel's depth.
        #[arg(long)]
        no_hull: bool,
        /// The hull-less flume's 2D twin (implies --no-hull), as DIR/<case>_twin2d.toml: the
        /// x-z section of the same box, zones and depth at the coefh that keeps the 3D h, with a
        /// gauge every 0.1 L_WL along the centre line. A minute to run where the 3D check takes
        /// an hour: it screens a layout's wave (depth, zones, resolution) first; the mirror
        /// planes and the width only the 3D check shows.
        #[arg(long)]
        twin_2d: bool,
        /// The water's depth in 1/kappa of the longest wave, over the source's [near_field]
        /// below (default 2: at 1 the wave at the CG comes 10-15 deg late, at half the
        /// particles; docs/near_field.md).
        #[arg(long)]
        below: Option<f64>,
        /// A fine box around the hull at dp / RATIO (2, 3 or 4), over the source's
        /// [near_field] refine (default 0: one resolution): --dp is the coarse level's; the
        /// box holds refine_margin coarse kernel supports of water around the hull at rest
        /// (default 1.7) up to the domain's top (docs/near_field.md).
        #[arg(long, value_name = "RATIO")]
        refine: Option<u32>,
        /// Simulated time [s] (default: the wave's full height, its front's passage over the
        /// transom, then --periods encounter periods).
        #[arg(long)]
        end: Option<f64>,
        /// Encounter periods simulated after the wave's front has passed the transom at full
        /// height (the hull's transient and the periods motion measures; without the hull, the
        /// 3 rao waves waits and the 6 it fits, and one more).
        #[arg(long, default_value_t = 10.0)]
        periods: f64,
        /// When the wave starts [s]: a calm-water start. With the hull, DIR/calm.toml is the
        /// first case stopped 0.01 s before it: run it once, and each case's wave from its
        /// checkpoint (sph --start-from DIR/calm/checkpoint.bin).
        #[arg(long, default_value_t = 0.0)]
        wave_start: f64,
        /// Over how long the wave's height rises to full [s] (a half cosine).
        #[arg(long, default_value_t = 0.0)]
        ramp: f64,
    },
}

/// Reads and checks an STL (vertices welded by value, in the file's units).
pub fn load_surface(path: &Path, allow_open: bool) -> Result<Surface> {
    checked_surface(path, &Mesh::read(path)?, allow_open, None)
}

/// Largest plausible hull or body size [m]: past it, the STL's units are likely not metres.
const LARGEST_BODY_M: f64 = 50.0;
const SMALLEST_BODY_M: f64 = 0.01;

/// Body `i` of the case as the case means it (welded with its `weld`, or `weld` when given,
/// scaled by its `stl_scale`), checked; says how many vertices were welded and warns when its
/// size looks like the wrong units.
/// With `defects`, a mesh with open or non-manifold edges has them written there as VTK lines.
pub fn load_body(
    case: &Case,
    i: usize,
    allow_open: bool,
    weld: Option<f64>,
    defects: Option<&Path>,
) -> Result<Surface> {
    let path = case.body_stl(i);
    let (mesh, merged) = case.body_mesh(i, weld)?;
    let b = &case.body[i];
    let tol = weld.unwrap_or(b.weld);
    if merged > 0 && tol > 0.0 {
        eprintln!(
            "gencase: body {:?}: {merged} vertices welded within {tol} m",
            b.name
        );
    }
    let (lo, hi) = flume_schema::mesh::bounds(&mesh.vertices);
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    if !(SMALLEST_BODY_M..=LARGEST_BODY_M).contains(&size) {
        eprintln!(
            "gencase: warning: body {:?} is {size:.4} m across after stl_scale = {}: is the STL in the units that says (millimetres: stl_scale = 0.001)?",
            b.name, b.stl_scale
        );
    }
    checked_surface(&path, &mesh, allow_open, defects)
}

fn checked_surface(
    path: &Path,
    mesh: &Mesh,
    allow_open: bool,
    defects: Option<&Path>,
) -> Result<Surface> {
    let s = Surface::new(mesh);
    let r = &s.report;
    let mut wrote = String::new();
    if let Some(out) = defects.filter(|_| !r.defects.is_empty()) {
        write_atomic(out, |w| flume_schema::vtk::write_segments(&r.defects, w))
            .with_context(|| format!("writing {}", out.display()))?;
        wrote = format!(
            "; its {} defective edges are in {}",
            r.defects.len(),
            out.display()
        );
    }
    if !r.is_closed() && !allow_open {
        bail!(
            "{}: the mesh is not closed ({}){wrote}; fix the STL or pass --allow-open{}",
            path.display(),
            r.describe(),
            if defects.is_none() {
                " (--defects writes its open edges as VTK lines for ParaView)"
            } else {
                ""
            }
        );
    }
    if r.flipped + r.degenerate > 0 || r.inverted || !r.is_closed() {
        eprintln!("gencase: {}: {}", path.display(), r.describe());
    }
    Ok(s)
}

/// Writes a mesh as binary STL, atomically.
pub fn write_stl(path: &Path, mesh: &Mesh) -> Result<()> {
    let tris: Vec<stl_io::Triangle> = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = |i: usize| {
                let v = mesh.vertices[t[i]];
                stl_io::Vector::new([v[0] as f32, v[1] as f32, v[2] as f32])
            };
            let (a, b, c) = (
                mesh.vertices[t[0]],
                mesh.vertices[t[1]],
                mesh.vertices[t[2]],
            );
            let n = geom::normalized(geom::cross(geom::sub(b, a), geom::sub(c, a)));
            stl_io::Triangle {
                normal: stl_io::Vector::new([n[0] as f32, n[1] as f32, n[2] as f32]),
                vertices: [p(0), p(1), p(2)],
            }
        })
        .collect();
    write_atomic(path, |w| {
        let mut w = w;
        stl_io::write_stl(&mut w, tris.iter())
    })
    .with_context(|| format!("writing {}", path.display()))
}

/// `gencase near-field`: sizes one near field for `paths` and writes each case's into `out`.
fn near_field_cases(
    paths: &[PathBuf],
    out: &Path,
    dp: Option<f64>,
    coefh: Option<f64>,
    below: Option<f64>,
    refine: Option<u32>,
    opts: &near_field::Options,
) -> Result<()> {
    let mut cases: Vec<Case> = paths
        .iter()
        .map(|p| Case::load(p))
        .collect::<Result<_, _>>()?;
    if let Some(b) = below {
        if !(b.is_finite() && b > 0.0) {
            bail!("--below {b}: the depth in 1/kappa must be positive");
        }
        for c in &mut cases {
            c.near_field.get_or_insert_with(Default::default).below = b;
        }
    }
    if let Some(ratio) = refine {
        for c in &mut cases {
            c.near_field.get_or_insert_with(Default::default).refine = ratio;
        }
    }
    let dp = dp.unwrap_or(cases[0].resolution.dp);
    let coefh = coefh.unwrap_or(cases[0].resolution.coefh);
    if !(dp > 0.0 && dp.is_finite() && coefh > 0.0 && coefh.is_finite()) {
        bail!("--dp {dp} --coefh {coefh}: both must be positive");
    }
    let lay = near_field::size(&cases, dp, coefh)?;
    // The calm water the cases share: the first case, stopped 0.01 s (tens of steps) before the
    // waves start, since a run stops at its first step past its end.
    let calm = opts.wave_start > 0.0 && !opts.no_hull;
    if calm && opts.wave_start < 0.1 {
        bail!(
            "--wave-start {}: a calm-water start needs at least 0.1 s of calm water",
            opts.wave_start
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let first = calm.then_some(&cases[0]);
    let mut near = first
        .into_iter()
        .map(|c| (c, true))
        .chain(cases.iter().map(|c| (c, false)))
        .map(|(src, is_calm)| Ok((src, is_calm, near_field::near_case(src, &lay, opts, out)?)))
        .collect::<Result<Vec<_>>>()?;
    near_field::share_c0(near.iter_mut().map(|(src, _, c)| (*src, c)));
    for (src, is_calm, mut c) in near {
        if is_calm {
            c.name = "calm".into();
            c.description = format!(
                "{}'s near field in calm water, stopped before the waves start at {} s: its checkpoint starts every case of this folder (sph --start-from)",
                src.name, opts.wave_start
            );
            c.time.end = flume_schema::case::calm_water_end(opts.wave_start);
        }
        let text = near_field::to_toml(&c, src, &lay)?;
        let stem = if is_calm {
            "calm".into()
        } else {
            src.path
                .file_stem()
                .context("a case file has a name")?
                .to_string_lossy()
        };
        let suffix = if opts.twin_2d {
            "_twin2d"
        } else if opts.no_hull {
            "_nohull"
        } else {
            ""
        };
        let path = out.join(format!("{stem}{suffix}.toml"));
        // What is written must read back as a valid case, hull and all.
        let back = Case::from_str_at(&text, &path)
            .map_err(anyhow::Error::from)
            .and_then(|b| Ok(b.check_bodies().map(|_| b)?))
            .with_context(|| format!("the near-field case for {} does not check", stem))?;
        write_atomic(&path, |w| w.write_all(text.as_bytes()))
            .with_context(|| format!("writing {}", path.display()))?;
        let (fluid, y) = if opts.twin_2d {
            (lay.length * lay.depth / dp.powi(2), "2D".to_string())
        } else {
            (
                lay.length * lay.width * lay.depth / dp.powi(3),
                format!("y [0, {:.3}]", lay.width),
            )
        };
        eprintln!(
            "gencase: {}: x [0, {:.3}] {y} z [{:.3}, {:.3}] m, about {:.0} fluid particles at dp {dp}, {} s, {} zones -> {}",
            back.name,
            lay.length,
            -lay.depth,
            lay.top,
            fluid,
            back.time.end,
            back.relaxation.len(),
            path.display()
        );
    }
    Ok(())
}

fn hull(output: &Path, subdivide: u32) -> Result<()> {
    let t = hull::Targets::table1();
    let mut fitted = hull::fit(&t, 1000.0).map_err(anyhow::Error::msg)?;
    fitted.mesh = fitted.mesh.subdivided(subdivide as usize);
    write_stl(output, &fitted.mesh)?;
    let f = &fitted.floating;
    let s = Surface::new(&fitted.mesh);
    eprintln!(
        "gencase: wrote {} ({} triangles, volume {:.5} m^3)\n\
         gencase: floating with {} kg at rho 1000: draft {:.4} m, trim {:.4} deg = {:.6} rad (bow up +), CG {:.5} m above the water\n\
         gencase: L_WL {:.4} m (Table 1: {}), B_WL {:.4} m (Table 1: {}), L_OA {:.4} m, B {:.4} m; LCG/L_WL {:.4} (Table 1: {}); {} fit iterations",
        output.display(),
        fitted.mesh.triangles.len(),
        s.volume(),
        t.mass,
        f.draft,
        f.pitch.to_degrees(),
        f.pitch,
        f.cg_z,
        f.lwl,
        t.lwl,
        f.bwl,
        t.bwl,
        fitted.params.loa,
        2.0 * fitted.params.deck_half_beam,
        -t.cog()[0] / f.lwl,
        t.lcg_over_lwl,
        fitted.iterations
    );
    Ok(())
}

fn dump(path: &Path) -> Result<()> {
    let set = ParticleSet::read(path)?;
    flume_schema::csvio::write_stdout(|w| set.write_csv(w))
        .context("writing CSV to standard output")
}

/// Where the still water's lattice rows end (scene::Lattice::still_water_top), if it has any.
fn still_top(case: &Case) -> Option<f64> {
    case.domain
        .still_water
        .then(|| scene::Lattice::new(case).still_water_top())
}

/// The rows of summary.csv.
pub fn summary_rows(case: &Case, scene: &scene::Scene, seconds: f64) -> Vec<(String, String)> {
    let set = &scene.particles;
    let d = &case.domain;
    let mut rows: Vec<(String, String)> = vec![
        ("case".into(), case.name.clone()),
        ("dimension".into(), case.dimension.to_string()),
        ("dp_m".into(), set.dp.to_string()),
        ("coefh".into(), case.resolution.coefh.to_string()),
        ("h_m".into(), set.h.to_string()),
        ("boundary_layers".into(), scene.layers.to_string()),
        ("domain_x_min_m".into(), d.x[0].to_string()),
        ("domain_x_max_m".into(), d.x[1].to_string()),
        (
            "domain_y_min_m".into(),
            d.y.map_or(String::new(), |y| y[0].to_string()),
        ),
        (
            "domain_y_max_m".into(),
            d.y.map_or(String::new(), |y| y[1].to_string()),
        ),
        ("domain_z_min_m".into(), d.z[0].to_string()),
        ("domain_z_max_m".into(), d.z[1].to_string()),
        (
            "lattice_cells".into(),
            scene.cells.cells[..case.dimension as usize]
                .iter()
                .enumerate()
                .filter(|&(k, _)| !(case.dimension == 2 && k == 1))
                .map(|(_, c)| c.to_string())
                .collect::<Vec<_>>()
                .join("x"),
        ),
        (
            "snapped".into(),
            scene
                .cells
                .snapped()
                .iter()
                .map(|(a, e, c)| format!("{a}: {e:.3} dp -> {c}"))
                .collect::<Vec<_>>()
                .join("; "),
        ),
        ("particles_total".into(), set.len().to_string()),
    ];
    for k in ParticleKind::ALL {
        rows.push((format!("particles_{}", k.name()), set.count(k).to_string()));
    }
    for b in &scene.bodies {
        let unit = if case.dimension == 2 { "m2" } else { "m3" };
        rows.push((
            format!("body_{}_particles", b.name),
            b.particles.to_string(),
        ));
        rows.push((
            format!("body_{}_mesh_volume_{unit}", b.name),
            b.mesh_volume.to_string(),
        ));
        rows.push((
            format!("body_{}_particle_volume_{unit}", b.name),
            b.particle_volume.to_string(),
        ));
        rows.push((
            format!("body_{}_volume_difference_pct", b.name),
            (100.0 * (b.particle_volume - b.mesh_volume) / b.mesh_volume).to_string(),
        ));
    }
    rows.push(("wall_time_s".into(), format!("{seconds:.3}")));
    rows
}

/// The particle files' suffixes of the levels: particles.bin, particles_fine.bin.
pub const LEVEL_SUFFIX: [&str; 2] = ["", "_fine"];

/// What gencase made of a level, on stderr.
fn report(case: &Case, scene: &scene::Scene, seconds: f64, bin: &Path) {
    let set = &scene.particles;
    let buffer = set.count(ParticleKind::LevelBuffer);
    eprintln!(
        "gencase: {}: {} particles ({} fluid, {} wall, {} body, {} inlet, {} outlet{}), dp {} m, h {:.5} m, {} layers, {:.2} s -> {}",
        case.name,
        set.len(),
        set.count(ParticleKind::Fluid),
        set.count(ParticleKind::Wall),
        set.count(ParticleKind::Body),
        set.count(ParticleKind::InletBuffer),
        set.count(ParticleKind::OutletBuffer),
        if buffer > 0 {
            format!(", {buffer} level buffer")
        } else {
            String::new()
        },
        set.dp,
        set.h,
        scene.layers,
        seconds,
        bin.display()
    );
    for (axis, extent, kept) in scene.cells.snapped() {
        eprintln!(
            "gencase: note: domain.{axis} spans {extent:.3} dp, not a whole number: the lattice fills {kept} cells ({:.6} m) and leaves the last {:.3} dp empty",
            kept as f64 * set.dp,
            extent - kept as f64
        );
    }
    for b in &scene.bodies {
        eprintln!(
            "gencase: body {}: {} particles, mesh volume {:.6}, particle volume {:.6} ({:+.2} %)",
            b.name,
            b.particles,
            b.mesh_volume,
            b.particle_volume,
            100.0 * (b.particle_volume - b.mesh_volume) / b.mesh_volume
        );
    }
}

pub fn run(args: &Args) -> Result<()> {
    match &args.command {
        Some(Command::Hull { output, subdivide }) => return hull(output, *subdivide),
        Some(Command::NearField {
            cases,
            output,
            dp,
            coefh,
            no_hull,
            twin_2d,
            below,
            refine,
            end,
            periods,
            wave_start,
            ramp,
        }) => {
            let opts = near_field::Options {
                no_hull: *no_hull || *twin_2d,
                twin_2d: *twin_2d,
                end: *end,
                periods: *periods,
                wave_start: *wave_start,
                ramp: *ramp,
            };
            return near_field_cases(cases, output, *dp, *coefh, *below, *refine, &opts);
        }
        None => {}
    }
    if let Some(p) = &args.dump {
        return dump(p);
    }
    let case_path = args.case.as_ref().expect("clap requires a case");
    let start = Instant::now();
    let case = Case::load(case_path)?.with_resolution(args.dp, args.coefh)?;
    case.check_bodies()?;
    let surfaces: Vec<Surface> = (0..case.body.len())
        .map(|i| {
            let defects = args.defects.then(|| {
                args.output
                    .join(format!("defects_{}.vtk", case.body[i].name))
            });
            if defects.is_some() {
                std::fs::create_dir_all(&args.output)
                    .with_context(|| format!("creating {}", args.output.display()))?;
            }
            load_body(&case, i, args.allow_open, args.weld, defects.as_deref())
        })
        .collect::<Result<_>>()?;
    // One level, or two (`[refine]`): the coarse one in particles.bin, the fine one in
    // particles_fine.bin (refine.rs), each with its .vtk and its rows of summary.csv.
    let levels = if case.refine.is_some() {
        for (axis, given, used) in refine::moved_sides(&case) {
            eprintln!(
                "gencase: note: refine.{axis} side {given} m moved to {used:.6} m, the coarse lattice's nearest cell face (so the levels' cells tile the water)"
            );
        }
        let (coarse, fine) = refine::split(&case, &surfaces, args.inside)?;
        vec![(coarse, case.clone()), (fine, refine::fine_case(&case))]
    } else {
        vec![(
            scene::build_with(&case, &surfaces, args.inside)?,
            case.clone(),
        )]
    };
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    let mut rows = Vec::new();
    for (k, (scene, level_case)) in levels.iter().enumerate() {
        let suffix = LEVEL_SUFFIX[k];
        let bin = args.output.join(format!("particles{suffix}.bin"));
        scene.particles.write_bin(&bin)?;
        if !args.no_vtk {
            let p = args.output.join(format!("particles{suffix}.vtk"));
            write_atomic(&p, |w| flume_schema::vtk::write(&scene.particles, &[], w))
                .with_context(|| format!("writing {}", p.display()))?;
        }
        let prefix = if k == 0 { "" } else { "fine_" };
        rows.extend(
            summary_rows(level_case, scene, seconds)
                .into_iter()
                .map(|(q, v)| (format!("{prefix}{q}"), v)),
        );
        report(level_case, scene, seconds, &bin);
    }
    // The levels' water is the coarse lattice's (a fine level is made of its cells): one row.
    let top = still_top(&case);
    rows.push((
        "still_water_top_m".into(),
        top.map_or(String::new(), |z| z.to_string()),
    ));
    if let Some(top) = top.filter(|z| z.abs() > 1e-6 * case.resolution.dp) {
        eprintln!(
            "gencase: note: the still water's depth {:.6} m is {:.3} dp, not a whole number: its top row ends at z = {:+.4} m ({:+.2} dp), not at the still level z = 0; a domain.z[0] of {:.6} m would put it there",
            -case.domain.z[0],
            -case.domain.z[0] / case.resolution.dp,
            top,
            top / case.resolution.dp,
            -(-case.domain.z[0] / case.resolution.dp).round().max(1.0) * case.resolution.dp
        );
    }
    let summary = args.output.join("summary.csv");
    write_atomic(&summary, |w| Quantities::write(&rows, w))
        .with_context(|| format!("writing {}", summary.display()))?;
    if levels.len() == 1 {
        // A fine level left by an earlier run of a case with [refine] is not this case's.
        for ext in ["bin", "vtk"] {
            let stale = args
                .output
                .join(format!("particles{}.{ext}", LEVEL_SUFFIX[1]));
            if stale.exists() {
                std::fs::remove_file(&stale)
                    .with_context(|| format!("removing the stale {}", stale.display()))?;
            }
        }
    }
    Ok(())
}
