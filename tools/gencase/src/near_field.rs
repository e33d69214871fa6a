//! `gencase near-field`: the near-field flume of a seakeeping case (docs/near_field.md).
//!
//! The paper's flume (two wavelengths long, three beams wide, 2 m deep) is millions of particles
//! at its resolution; the hull only needs the water around it to be right. This module sizes a
//! box around the hull at rest from the case's `[near_field]` multiples (or their defaults) and
//! writes an ordinary case for it: the y >= 0 half behind the symmetry plane, a mirror plane for
//! its side (the paper's periodic sides, for a hull symmetric about its centre plane), the open
//! inlet and outlet, an upstream wave zone that holds the undisturbed wave, a
//! bottom wave zone that makes the water move as the deep water under it would, and the outlet's
//! current zone. Several cases sized together share one flume (the longest wave sets the depth),
//! so one calm-water start can serve them all.
//!
//! Along x, from the inlet (the current flows towards +x, the bow points to -x):
//!
//! ```text
//! | buffer | wave zone | ahead |  hull (bow .. transom)  | behind | current zone | buffer |
//! ```
//!
//! where `wave_zone`, `ahead`, `behind` and `outlet_zone` are multiples of the waterline length
//! L_WL; the side's mirror plane stands `beside` beams B from the centre plane; the water is `below` decay
//! depths 1/kappa of the longest wave deep, the lowest `bottom_zone` of it a wave zone.

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::case::{
    Axis, BoundaryMethod, Checks, Gauge, GaugeKind, Inlet, Integrator, NearField, Outlet, Refine,
    RelaxTarget, Relaxation, Side, Walls, ZoneEnd,
};
use flume_schema::mesh::Mesh;
use std::path::{Component, Path, PathBuf};

/// The hull as it floats at rest in its case's domain.
#[derive(Debug, Clone, PartialEq)]
pub struct HullAtRest {
    /// The foremost (bow, lowest x) and aftmost (transom) points [m].
    pub x_bow: f64,
    pub x_transom: f64,
    /// The hull's CG along x [m].
    pub x_cg: f64,
    /// The waterline's length: the extent along x where the hull cuts z = 0 [m].
    pub l_wl: f64,
    /// The largest beam [m].
    pub beam: f64,
    /// The keel's depth below z = 0 and the deck's top [m].
    pub draft: f64,
    pub top: f64,
}

impl HullAtRest {
    /// Body 0 of a case, placed as the case places it.
    pub fn of(case: &Case) -> Result<HullAtRest> {
        if case.body.is_empty() {
            bail!(
                "{}: the case has no [[body]]: a near field is sized around a hull",
                case.path.display()
            );
        }
        let b = &case.body[0];
        let (mesh, _) = case
            .body_mesh(0, None)
            .with_context(|| format!("{}: body {:?}", case.path.display(), b.name))?;
        Ok(HullAtRest::from_mesh(&mesh, b.cog, b.position, b.rotation))
    }

    pub fn from_mesh(mesh: &Mesh, cog: [f64; 3], position: [f64; 3], rot: [f64; 3]) -> HullAtRest {
        let placed: Vec<[f64; 3]> = mesh
            .vertices
            .iter()
            .map(|&v| Mesh::place(v, cog, position, rot))
            .collect();
        let (lo, hi) = flume_schema::mesh::bounds(&placed);
        // The waterline: the x of every vertex under z = 0 and of every edge's crossing of it.
        let (mut wl0, mut wl1) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut take = |x: f64| {
            wl0 = wl0.min(x);
            wl1 = wl1.max(x);
        };
        for t in &mesh.triangles {
            for k in 0..3 {
                let (a, b) = (placed[t[k]], placed[t[(k + 1) % 3]]);
                if a[2] <= 0.0 {
                    take(a[0]);
                }
                if (a[2] < 0.0) != (b[2] < 0.0) {
                    let s = a[2] / (a[2] - b[2]);
                    take(a[0] + s * (b[0] - a[0]));
                }
            }
        }
        HullAtRest {
            x_bow: lo[0],
            x_transom: hi[0],
            x_cg: position[0],
            l_wl: (wl1 - wl0).max(0.0),
            beam: hi[1] - lo[1],
            draft: -lo[2],
            top: hi[2],
        }
    }

    fn same_as(&self, o: &HullAtRest) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs());
        close(self.x_transom - self.x_bow, o.x_transom - o.x_bow)
            && close(self.x_cg - self.x_bow, o.x_cg - o.x_bow)
            && close(self.l_wl, o.l_wl)
            && close(self.beam, o.beam)
            && close(self.draft, o.draft)
            && close(self.top, o.top)
    }
}

/// The near field's box and zones [m], in the new domain's coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub spec: NearField,
    pub hull: HullAtRest,
    /// The longest wave's wavenumber [1/m].
    pub kappa_min: f64,
    pub dp: f64,
    pub coefh: f64,
    pub buffer: f64,
    pub length: f64,
    /// The side's mirror plane y and the bottom's z (negative).
    pub width: f64,
    pub depth: f64,
    pub top: f64,
    pub wave_zone: [f64; 2],
    pub current_zone: [f64; 2],
    /// The bottom zone's z range; empty when the spec has none.
    pub bottom_zone: Option<[f64; 2]>,
    pub side_zone: Option<[f64; 2]>,
    /// The fine box around the hull (`[near_field] refine`), its sides on the coarse lattice's
    /// cell faces; none at one resolution.
    pub refine: Option<Refine>,
    /// Where the hull's bow, CG and transom go.
    pub x_bow: f64,
    pub x_cg: f64,
    pub x_transom: f64,
}

/// One flume for all `cases` (the same hull in each) at spacing dp and coefh.
pub fn size(cases: &[Case], dp: f64, coefh: f64) -> Result<Layout> {
    let first = cases.first().context("no case to size a near field for")?;
    let spec = first.near_field.clone().unwrap_or_default();
    let hull = HullAtRest::of(first)?;
    let mut kappa_min = f64::INFINITY;
    for (k, c) in cases.iter().enumerate() {
        if c.near_field.clone().unwrap_or_default() != spec {
            bail!(
                "{} and {}: their [near_field] sections differ; cases sized together share one flume",
                first.path.display(),
                c.path.display()
            );
        }
        if k > 0 && !HullAtRest::of(c)?.same_as(&hull) {
            bail!(
                "{} and {}: their hulls differ at rest; cases sized together share one flume and one hull",
                first.path.display(),
                c.path.display()
            );
        }
        if c.dimension != 3 {
            bail!(
                "{}: a near field is 3D (dimension = {})",
                c.path.display(),
                c.dimension
            );
        }
        if c.current_u0() <= 0.0 {
            bail!(
                "{}: a near field needs a [current] (the towing speed) towards +x",
                c.path.display()
            );
        }
        let w = c.resolved_wave().with_context(|| {
            format!(
                "{}: a near field is sized by its wave: the case has no [wave]",
                c.path.display()
            )
        })?;
        kappa_min = kappa_min.min(w.kappa);
    }
    if !(hull.l_wl > 0.0 && hull.draft > 0.0) {
        bail!(
            "{}: the hull does not cut the still water at rest (waterline length {:.4} m, draft {:.4} m)",
            first.path.display(),
            hull.l_wl,
            hull.draft
        );
    }
    let h = coefh * 3f64.sqrt() * dp;
    let support = 2.0 * h;
    let buffer = spec
        .buffer
        .unwrap_or_else(|| (((support + dp) / dp).ceil() * dp).max(0.15));
    if buffer < support {
        bail!(
            "near_field.buffer = {buffer} m: shorter than the kernel support 2h = {support:.4} m at dp {dp}"
        );
    }
    // Every distance to 0.1 mm, so the case reads plainly (an STL's f32 vertices would carry
    // their noise into each one); the hull is moved by a whole 0.1 mm too.
    let r = |v: f64| (v * 1e4).round() / 1e4;
    let l = hull.l_wl;
    let wave_zone = [buffer, r(buffer + spec.wave_zone * l)];
    let shift = r(wave_zone[1] + spec.ahead * l - hull.x_bow);
    let x_bow = hull.x_bow + shift;
    let x_transom = hull.x_transom + shift;
    let x_cg = hull.x_cg + shift;
    let current_zone = [
        r(x_transom + spec.behind * l),
        r(x_transom + (spec.behind + spec.outlet_zone) * l),
    ];
    // The domain's extents in whole dp, so the lattice fills it to its walls and its outlet.
    let whole = |v: f64| (v / dp - 1e-9).ceil() * dp;
    let length = whole(current_zone[1] + buffer);
    let depth = whole(spec.below / kappa_min);
    let bottom_zone =
        (spec.bottom_zone > 0.0).then(|| [-depth, r(-depth + spec.bottom_zone / kappa_min)]);
    let width = whole(spec.beside * hull.beam);
    let side_zone = (spec.side_zone > 0.0).then(|| [r(width - spec.side_zone * hull.beam), width]);
    // Keep the hull two kernel supports clear of the bottom's zone (or the bottom) and of the side
    // wall's zone (or the wall): a body near a boundary rests high (docs/validation.md), and a
    // zone's forcing would act on the hull's own flow.
    let floor = bottom_zone.map_or(-depth, |z| z[1]);
    if -hull.draft - 2.0 * support < floor {
        bail!(
            "the near field's bottom (its zone's top at z = {floor:.4} m) is within two kernel supports ({:.4} m) of the keel (z = {:.4} m): raise near_field.below or lower bottom_zone",
            2.0 * support,
            -hull.draft
        );
    }
    let wall = side_zone.map_or(width, |z| z[0]);
    if 0.5 * hull.beam + 2.0 * support > wall {
        bail!(
            "the near field's side (its zone or mirror plane at y = {wall:.4} m) is within two kernel supports ({:.4} m) of the hull's side (y = {:.4} m): raise near_field.beside",
            2.0 * support,
            0.5 * hull.beam
        );
    }
    // The top: room for the hull to rise and for the highest crest, and no more (the cells of
    // air cost the neighbour search).
    let crest = cases
        .iter()
        .filter_map(|c| c.resolved_wave())
        .map(|w| w.height)
        .fold(0.0, f64::max);
    let top = whole((hull.top + 0.2).max(2.0 * crest) + depth) - depth;
    let refine = refine_box(
        &spec,
        support,
        [x_bow, x_transom],
        &hull,
        [buffer, current_zone[0]],
        [wall, width],
        floor,
        [depth, top],
        dp,
    )?;
    Ok(Layout {
        spec,
        hull,
        kappa_min,
        dp,
        coefh,
        buffer,
        length,
        width,
        depth,
        top,
        wave_zone,
        current_zone,
        bottom_zone,
        side_zone,
        refine,
        x_bow,
        x_cg,
        x_transom,
    })
}

/// The fine box of `[near_field] refine`: the hull at rest (its bow and transom at `x_hull`)
/// and `refine_margin` coarse kernel supports of water around it, from the centre plane to the
/// domain's top, each side moved outwards onto the coarse lattice's cell faces (the domain's
/// corner (0, 0, -depth) plus whole dp) so gencase need not move it. The margin must hold the
/// coarse level's buffer (w_c, its support in whole dp, inside the box's faces) and a fine
/// support beyond it: the buffer's far side makes coarse particles from the fine water's
/// velocity there, which the hull's own particles must not enter. A side that would leave less
/// than a coarse support of coarse water before the side's zone or mirror plane (`[wall,
/// width]`) goes to the mirror plane: no interface there. Refused where the box would reach
/// into the inlet's buffer or the outlet's current zone (`x_free`), or leave less than a coarse
/// support of coarse water above the bottom's zone (`floor`).
#[allow(clippy::too_many_arguments)]
fn refine_box(
    spec: &NearField,
    support: f64,
    x_hull: [f64; 2],
    hull: &HullAtRest,
    x_free: [f64; 2],
    [wall, width]: [f64; 2],
    floor: f64,
    [depth, top]: [f64; 2],
    dp: f64,
) -> Result<Option<Refine>> {
    if spec.refine == 0 {
        return Ok(None);
    }
    if !(2..=4).contains(&spec.refine) {
        bail!(
            "near_field.refine = {}: the fine box's ratio is 2, 3 or 4 (0: none)",
            spec.refine
        );
    }
    // The coarse level's buffer depth, as refine::buffer_depth will make it.
    let shell = crate::scene::layers_for(support, dp) as f64 * dp;
    let least = (shell + support / spec.refine as f64) / support;
    if !(spec.refine_margin.is_finite() && spec.refine_margin >= least) {
        bail!(
            "near_field.refine_margin = {}: at least {least:.3} coarse kernel supports here, the coarse level's buffer inside the box ({shell:.4} m) and a fine support beyond it, so the buffer's far side does not reach the hull",
            spec.refine_margin
        );
    }
    let m = spec.refine_margin * support;
    let down = |v: f64, o: f64| o + ((v - o) / dp + 1e-9).floor() * dp;
    let up = |v: f64, o: f64| o + ((v - o) / dp - 1e-9).ceil() * dp;
    let snap = |v: f64| (v * 1e9).round() / 1e9;
    let x = [snap(down(x_hull[0] - m, 0.0)), snap(up(x_hull[1] + m, 0.0))];
    let mut y = [0.0, snap(up(0.5 * hull.beam + m, 0.0))];
    if y[1] > wall - support {
        y[1] = width;
    }
    let z = [snap(down(-hull.draft - m, -depth)), top];
    if x[0] < x_free[0] + support || x[1] > x_free[1] {
        bail!(
            "the fine box x = [{:.4}, {:.4}] ({} coarse supports around the hull) reaches within a support of the inlet's buffer (to {:.4}) or into the current zone (from {:.4}): lower near_field.refine_margin or raise ahead / behind",
            x[0],
            x[1],
            spec.refine_margin,
            x_free[0],
            x_free[1]
        );
    }
    if z[0] < floor + support {
        bail!(
            "the fine box's bottom z = {:.4} leaves less than a coarse kernel support ({support:.4} m) of coarse water above the bottom (its zone's top at z = {floor:.4}): lower near_field.refine_margin or raise below",
            z[0]
        );
    }
    Ok(Some(Refine {
        x,
        y: Some(y),
        z: Some(z),
        ratio: spec.refine,
        flux_correction: false,
        time_step_ratio: 1,
        two_sided: false,
        pressure_difference: 0.0,
    }))
}

/// Options of a near-field case beyond its layout.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The flume without its hull: the undisturbed-flume check (`make flume-check`).
    pub no_hull: bool,
    /// The hull-less flume's 2D twin: its x-z section with the same kernel width, a minute's
    /// run where the 3D check is an hour (`make flume-check-2d`).
    pub twin_2d: bool,
    /// Simulated time [s]; by default the wave's full height, its front's passage over the
    /// transom, then `periods` encounter periods.
    pub end: Option<f64>,
    /// Encounter periods after the front has passed the transom at full height.
    pub periods: f64,
    /// The wave's start and ramp [s] ([wave] start, ramp): a calm-water start runs the flume
    /// to just before `wave_start` once, and each case's wave from its checkpoint.
    pub wave_start: f64,
    pub ramp: f64,
}

fn gauge(name: &str, kind: GaugeKind, x: f64, y: f64, z: Option<f64>) -> Gauge {
    Gauge {
        name: name.into(),
        kind,
        x: (x * 1e4).round() / 1e4,
        y,
        z,
    }
}

fn zone(
    axis: Axis,
    range: [f64; 2],
    x_range: Option<[f64; 2]>,
    target: RelaxTarget,
    peak: ZoneEnd,
) -> Relaxation {
    Relaxation {
        from: range[0],
        to: range[1],
        axis,
        x_range,
        target,
        peak,
        psi: 0.1,
        beta: 6.0,
        rate: 1000.0,
    }
}

/// The near-field case of `src` in `layout`, to be written into `out_dir` (the hull's STL path
/// is made relative to it).
pub fn near_case(src: &Case, layout: &Layout, opts: &Options, out_dir: &Path) -> Result<Case> {
    let lay = layout;
    let mut c = src.clone();
    c.near_field = None;
    c.resolution.dp = lay.dp;
    c.resolution.coefh = lay.coefh;
    c.periodic_y = false;
    c.symmetry_y0 = true;
    // The side: a mirror plane, as free slip as a wall and without its particles; with the
    // centre plane's mirror it is the paper's periodic flume of width 2 W (y_images.rs).
    c.mirror_y_max = true;
    c.domain.x = [0.0, lay.length];
    c.domain.y = Some([0.0, lay.width]);
    c.domain.z = [-lay.depth, lay.top];
    c.domain.still_water = true;
    c.refine = lay.refine.clone();
    if c.refine.is_some() && c.time.integrator != Integrator::Symplectic {
        // Two levels step together through the Symplectic's predictor and corrector (sph's
        // levels.rs): the fine box's near field takes the Symplectic whatever its source says.
        eprintln!(
            "gencase: {}: two levels (--refine) run the Symplectic integrator, not the source's {}",
            c.name,
            c.time.integrator.name()
        );
        c.time.integrator = Integrator::Symplectic;
    }
    c.fluid_block.clear();
    c.sponge.clear();
    c.walls = Some(Walls {
        sides: vec![Side::Bottom],
        method: BoundaryMethod::Mdbc,
        free_slip: vec![Side::Bottom],
    });
    let grid_nt = src.inlet.as_ref().map_or(128, |i| i.grid_nt);
    c.inlet = Some(Inlet {
        length: lay.buffer,
        grid_nt,
    });
    c.outlet = Some(Outlet { length: lay.buffer });
    // The y and z zones stop where the current zone starts: there the wake is turned into the
    // bare current, which a wave target would fight.
    let across = Some([lay.buffer, lay.current_zone[0]]);
    let mut zones = Vec::new();
    if lay.wave_zone[1] > lay.wave_zone[0] {
        zones.push(Relaxation {
            psi: lay.spec.wave_zone_psi,
            beta: lay.spec.wave_zone_beta,
            ..zone(
                Axis::X,
                lay.wave_zone,
                None,
                RelaxTarget::Wave,
                ZoneEnd::From,
            )
        });
    }
    zones.push(zone(
        Axis::X,
        lay.current_zone,
        None,
        RelaxTarget::Current,
        ZoneEnd::To,
    ));
    if let Some(z) = lay.bottom_zone {
        zones.push(zone(Axis::Z, z, across, RelaxTarget::Wave, ZoneEnd::From));
    }
    if let Some(y) = lay.side_zone {
        zones.push(zone(Axis::Y, y, across, RelaxTarget::Wave, ZoneEnd::To));
    }
    c.relaxation = zones;
    if let Some(w) = c.wave.as_mut() {
        w.start = opts.wave_start;
        w.ramp = opts.ramp;
    }
    let wave = c.resolved_wave().expect("sized with a wave");
    let t_enc = 2.0 * std::f64::consts::PI / wave.omega_enc(src.current_u0());
    let upstream = lay.wave_zone[1];
    if !(opts.periods.is_finite() && opts.periods >= 2.0) {
        bail!(
            "--periods {}: at least 2 encounter periods after the wave's front",
            opts.periods
        );
    }
    // The wave's front moves at U0 plus its group velocity (deep water: half the phase speed);
    // once it has passed the transom (the last gauge without the hull; a 2D twin's last is its
    // farthest along-gauge, by the current zone) at full height, the periods the hull settles
    // in and motion measures (rao waves waits 3 and fits 6).
    let cg = 0.5 * wave.omega_gen / wave.kappa;
    let last = if opts.twin_2d {
        twin_gauges(lay).last().copied().unwrap_or(lay.x_transom)
    } else {
        lay.x_transom
    };
    let front = (last.max(lay.x_transom) - lay.buffer) / (src.current_u0() + cg);
    c.time.end = opts
        .end
        .unwrap_or(((wave.full_from() + front + opts.periods * t_enc) * 100.0).ceil() / 100.0);
    if opts.no_hull {
        c.name = format!("{}_nohull", src.name);
        c.description = format!(
            "{}: the near-field flume without its hull (the undisturbed-flume check)",
            src.name
        );
        c.body.clear();
        c.gauge = vec![
            gauge("upstream", GaugeKind::Elevation, upstream, 0.0, None),
            gauge("bow", GaugeKind::Elevation, lay.x_bow, 0.0, None),
            gauge("cg", GaugeKind::Elevation, lay.x_cg, 0.0, None),
            gauge("transom", GaugeKind::Elevation, lay.x_transom, 0.0, None),
            gauge(
                "cg_current",
                GaugeKind::Velocity,
                lay.x_cg,
                0.0,
                Some(-lay.hull.draft),
            ),
        ];
        c.checks = Some(Checks {
            interval: 0.1,
            energy: false,
            energy_tolerance: 0.01,
            count_band: Some(0.05),
            lost: 0,
        });
    } else {
        c.name = src.name.clone();
        c.description = format!(
            "{}: the near-field flume (gencase near-field)",
            src.description
        );
        // Each source places its hull at its own x: move it so its bow lands on the layout's.
        let shift = lay.x_bow - HullAtRest::of(src)?.x_bow;
        let b = &mut c.body[0];
        b.position[0] = ((b.position[0] + shift) * 1e9).round() / 1e9;
        let stl = src.body_stl(0);
        b.stl = relative_to(&stl, out_dir)?;
        // Beside the hull, half-way to the side plane: the wave the hull meets, and its own.
        let y = (0.5 * (0.5 * lay.hull.beam + lay.width) * 1e4).round() / 1e4;
        c.gauge = vec![
            gauge("upstream", GaugeKind::Elevation, upstream, 0.0, None),
            gauge("beside_bow", GaugeKind::Elevation, lay.x_bow, y, None),
            gauge("beside_cg", GaugeKind::Elevation, lay.x_cg, y, None),
            gauge(
                "beside_transom",
                GaugeKind::Elevation,
                lay.x_transom,
                y,
                None,
            ),
        ];
    }
    if opts.twin_2d {
        if !opts.no_hull {
            bail!("a near field's 2D twin is the flume without its hull: no_hull with twin_2d");
        }
        twin_2d(&mut c, lay);
    }
    // A 3D snapshot with its VTK is about 180 bytes a particle: every 0.25 s keeps a 17 s run
    // of 50 000 particles under 1 GB.
    c.output.snapshot_interval = c.output.snapshot_interval.max(0.25);
    c.output.checkpoint_interval = 0.5;
    Ok(c)
}

/// The speed of sound of a flume's cases that leave c0 to its default: the largest
/// [`Case::c0_min`] among them, each of the near field's own depth and its own wave. One speed
/// for all, since a case's wave starts from the calm water's checkpoint only on the same flume
/// (sph's `calm_case` keeps c0), and the near field's depth (1 to 2 / kappa, not the towing
/// tank's 2 m) sets 10 sqrt(g d) where the case's own default would. A case that names its c0
/// keeps it, as the paper's cases do: the artificial viscosity (alpha h c0) and the density
/// diffusion (delta h c0) go with c0, and case 3's near field at 36.5 m/s instead of 45 moved
/// its pitch RAO by +6.8 % (docs/validation.md, "c0 from the near field's depth").
pub fn share_c0<'a>(cases: impl Iterator<Item = (&'a Case, &'a mut Case)>) {
    let open: Vec<&mut Case> = cases
        .filter(|(src, _)| src.fluid.c0.is_none())
        .map(|(_, c)| c)
        .collect();
    let c0 = open.iter().map(|c| c.c0_min()).fold(0.0, f64::max);
    for c in open {
        // Up to the next 0.01 m/s: a short number in the written case, never under the Mach
        // limit that the case check holds it to.
        c.fluid.c0 = Some((c0 * 100.0).ceil() / 100.0);
    }
}

/// Makes the hull-less near field `c` its 2D twin: the x-z section of the same box, zones and
/// depth, without the y planes and the side zone, at the coefh that gives the 3D kernel's h
/// (h = coefh sqrt(D) dp), with a gauge every 0.1 L_WL from the inlet's plane to the current
/// zone beside the check's four. What it cannot show: the wave's spreading across the width and
/// the mirror planes' images (3D only), so it screens a layout before the 3D check, not
/// instead of it.
fn twin_2d(c: &mut Case, lay: &Layout) {
    c.dimension = 2;
    c.resolution.coefh = (lay.coefh * 1.5f64.sqrt() * 1e4).round() / 1e4;
    c.symmetry_y0 = false;
    c.mirror_y_max = false;
    c.domain.y = None;
    if let Some(r) = c.refine.as_mut() {
        r.y = None;
    }
    c.relaxation.retain(|z| z.axis != Axis::Y);
    c.name = c.name.replace("_nohull", "_twin2d");
    c.description = format!(
        "{} (its 2D twin: the x-z section at the same h)",
        c.description
    );
    for (k, x) in twin_gauges(lay).into_iter().enumerate() {
        c.gauge.push(gauge(
            &format!("along{k:02}"),
            GaugeKind::Elevation,
            x,
            0.0,
            None,
        ));
    }
}

/// A 2D twin's along-gauges: every 0.1 L_WL from the inlet's plane to the current zone.
fn twin_gauges(lay: &Layout) -> Vec<f64> {
    let step = 0.1 * lay.hull.l_wl;
    let n = ((lay.current_zone[0] - lay.buffer) / step).floor() as usize;
    (0..=n).map(|k| lay.buffer + k as f64 * step).collect()
}

/// `target` as a path relative to the folder `base` (both made absolute first).
fn relative_to(target: &Path, base: &Path) -> Result<PathBuf> {
    let t =
        std::fs::canonicalize(target).with_context(|| format!("resolving {}", target.display()))?;
    let b = std::fs::canonicalize(base).with_context(|| format!("resolving {}", base.display()))?;
    let (tc, bc): (Vec<Component>, Vec<Component>) =
        (t.components().collect(), b.components().collect());
    let common = tc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    let mut p = PathBuf::new();
    for _ in common..bc.len() {
        p.push("..");
    }
    for c in &tc[common..] {
        p.push(c.as_os_str());
    }
    Ok(p)
}

/// The case as TOML, after a header that says where each distance comes from.
pub fn to_toml(c: &Case, src: &Case, lay: &Layout) -> Result<String> {
    let s = &lay.spec;
    let h = &lay.hull;
    let k = 1.0 / lay.kappa_min;
    let mut out = String::new();
    let mut line = |t: String| {
        out.push_str("# ");
        out.push_str(&t);
        out.push('\n');
    };
    line(format!(
        "Written by `gencase near-field` from {} (docs/near_field.md); edit the source's",
        src.path.display()
    ));
    line("[near_field] and run it again rather than this file.".into());
    line(format!(
        "Hull at rest: L_WL {:.4} m, B {:.4} m, draft {:.4} m; longest wave of the set: 1/kappa {k:.4} m.",
        h.l_wl, h.beam, h.draft
    ));
    line(format!(
        "dp {} m, coefh {}: buffers {:.4} m (the kernel support and one dp, at least 0.15 m).",
        lay.dp, lay.coefh, lay.buffer
    ));
    line(format!(
        "x: wave zone [{:.4}, {:.4}] = {} L_WL (psi {}, beta {}); ahead {} L_WL to the bow at {:.4}; transom {:.4};",
        lay.wave_zone[0],
        lay.wave_zone[1],
        s.wave_zone,
        s.wave_zone_psi,
        s.wave_zone_beta,
        s.ahead,
        lay.x_bow,
        lay.x_transom
    ));
    line(format!(
        "   behind {} L_WL to the current zone [{:.4}, {:.4}] = {} L_WL; outlet to {:.4}.",
        s.behind, lay.current_zone[0], lay.current_zone[1], s.outlet_zone, lay.length
    ));
    if c.dimension == 2 {
        line(format!(
            "2D twin of the 3D near field (its x-z section): coefh {:.4} keeps the 3D h = {:.4} m; no y.",
            c.resolution.coefh,
            lay.coefh * 3f64.sqrt() * lay.dp
        ));
    } else {
        line(format!(
            "y: symmetry plane at 0, mirror plane at {:.4} = {} B (the paper's periodic sides){}.",
            lay.width,
            s.beside,
            lay.side_zone.map_or(String::new(), |z| format!(
                ", wave zone [{:.4}, {:.4}] = {} B",
                z[0], z[1], s.side_zone
            ))
        ));
    }
    line(format!(
        "z: free-slip bottom at {:.4} = {} / kappa{}.",
        -lay.depth,
        s.below,
        lay.bottom_zone.map_or(String::new(), |z| format!(
            ", wave zone [{:.4}, {:.4}] = {} / kappa",
            z[0], z[1], s.bottom_zone
        ))
    ));
    if let Some(f) = &c.refine {
        line(format!(
            "Fine box at dp {} m (ratio {}): x [{:.4}, {:.4}], z from {:.4} to the top{}: {} coarse supports around the hull.",
            lay.dp / f.ratio as f64,
            f.ratio,
            f.x[0],
            f.x[1],
            f.z.map_or(-lay.depth, |z| z[0]),
            f.y.map_or(String::new(), |y| format!(", y to {:.4}", y[1])),
            s.refine_margin
        ));
    }
    out.push_str(&c.to_toml().context("writing the near-field case as TOML")?);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_hull_at_rest_has_its_waterline_beam_and_draft() {
        // A 1.0 x 0.4 x 0.2 box, its CG at its centre, placed 0.05 m deep below z = 0 at its
        // bottom... i.e. the centre at z = 0.05: draft 0.05, waterline the box's length.
        let m = Mesh::cuboid([-0.5, -0.2, -0.1], [0.5, 0.2, 0.1]);
        let h = HullAtRest::from_mesh(&m, [0.0; 3], [2.0, 0.0, 0.05], [0.0; 3]);
        assert!((h.x_bow - 1.5).abs() < 1e-12 && (h.x_transom - 2.5).abs() < 1e-12);
        assert!((h.l_wl - 1.0).abs() < 1e-12, "{}", h.l_wl);
        assert!((h.beam - 0.4).abs() < 1e-12);
        assert!((h.draft - 0.05).abs() < 1e-12);
        assert!((h.top - 0.15).abs() < 1e-12);
        // Pitched by 0.1 rad about its CG, the waterline is where the tilted bottom and ends cut
        // z = 0: the bottom z = 0.05 - 0.1 cos(0.1) + x sin(0.1) (x from the CG, bow at -x up
        // for positive pitch... computed both ways below) reaches 0 inside the box.
        let p = HullAtRest::from_mesh(&m, [0.0; 3], [2.0, 0.0, 0.05], [0.0, 0.1, 0.0]);
        let (s, co) = (0.1f64.sin(), 0.1f64.cos());
        // A point (x, z) of the box maps to (x co + z s, -x s + z co) + (2, 0.05). The bottom
        // edge z = -0.1 meets z' = 0 at x = (0.05 - 0.1 co) / s; the waterline runs from there
        // to the end whose top corner is still wet, or its crossing.
        let x_cut = (0.05 - 0.1 * co) / s; // along the bottom, from the CG
        let x0 = x_cut * co - 0.1 * s; // in the domain, relative to 2.0
        // The other end: x = +0.5 face, z' = -0.5 s + z co + 0.05 = 0 at z = (0.5 s - 0.05) / co.
        let z_end = (0.5 * s - 0.05) / co;
        let x1 = 0.5 * co + z_end * s;
        assert!(
            (p.l_wl - (x1 - x0).abs()).abs() < 1e-9,
            "{} vs {}",
            p.l_wl,
            x1 - x0
        );
    }

    #[test]
    fn cases_that_leave_c0_to_its_default_share_the_near_field_s_own() {
        // Cases 1 and 3 of the paper without their c0 = 45: one flume, one speed for both (a
        // case's wave starts from the calm water's checkpoint only at the same c0), 10 times the
        // fastest of the current plus either wave's orbital speed and sqrt(g d) at the near
        // field's depth, to 0.01 m/s above; a case that names its c0 keeps it.
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases");
        let load = |n: &str| {
            let mut c = Case::load(&root.join(n)).unwrap();
            c.fluid.c0 = None;
            c
        };
        let src = [load("case1.toml"), load("case3.toml")];
        let lay = size(&src, 0.05, 1.0).unwrap();
        let dir = std::env::temp_dir();
        let opts = Options {
            periods: 4.0,
            ..Options::default()
        };
        let near = |s: &Case| near_case(s, &lay, &opts, &dir).unwrap();
        let mut cases: Vec<Case> = src.iter().map(near).collect();
        share_c0(src.iter().zip(cases.iter_mut()));
        let g = src[0].fluid.gravity;
        let fastest = src
            .iter()
            .map(|c| c.current_u0() + c.resolved_wave().unwrap().orbital_speed())
            .fold((g * lay.depth).sqrt(), f64::max);
        let c0 = (10.0 * fastest * 100.0).ceil() / 100.0;
        assert_eq!((cases[0].fluid.c0, cases[1].fluid.c0), (Some(c0), Some(c0)));
        // Shallower than the towing tank's 2 m, so slower than its 10 sqrt(g 2 m) = 44.3 m/s.
        assert!(c0 < 10.0 * (g * 2.0).sqrt() && lay.depth < 2.0, "{c0}");
        let mut named = src[1].clone();
        named.fluid.c0 = Some(45.0);
        let mut kept = near(&named);
        share_c0(std::iter::once((&named, &mut kept)));
        assert_eq!(kept.fluid.c0, Some(45.0));
    }

    #[test]
    fn relative_paths_climb_out_of_the_base() {
        let d = std::env::temp_dir().join(format!("nf_rel_{}", std::process::id()));
        std::fs::create_dir_all(d.join("a/b")).unwrap();
        std::fs::create_dir_all(d.join("c")).unwrap();
        std::fs::write(d.join("c/hull.stl"), b"x").unwrap();
        let r = relative_to(&d.join("c/hull.stl"), &d.join("a/b")).unwrap();
        assert_eq!(r, PathBuf::from("../../c/hull.stl"));
        std::fs::remove_dir_all(&d).unwrap();
    }
}
