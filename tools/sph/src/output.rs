//! Run outputs: snapshots (particle file + VTK), effect tables, the run log, checkpoints.

use crate::effects::{EffectState, Table};
use crate::model::{Model, Part};
use crate::solver::{DtStats, Solver};
use crate::state::State;
use anyhow::{Context, Result};
use flume_schema::atomic::write_atomic;
use flume_schema::binfile::{self, Kind};
use flume_schema::particles::ParticleSet;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::Path;

/// Version 2: density in f64, static particle data and the id counter in the state, the
/// fingerprint of the case, the particles and the layout. Version 3: the core's ledger (mass
/// created and removed, fluid lost) and the stability checks' state. Version 4: the calm-water
/// fingerprint (the case without its wave) and the wave's start. Version 5: one level's state
/// or two (`[refine]`, model.rs), and the coupling's.
pub const CHECKPOINT: Kind = Kind {
    magic: *b"FLUMECHK",
    version: 5,
    what: "sph checkpoint",
};

/// What a checkpoint was made from: a resume with anything else is refused.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// The case after defaults and resolution overrides.
    pub case: u64,
    /// The initial particles (whatever file, .bin or .csv, they came from).
    pub particles: u64,
    /// The state's layout (state::LAYOUT).
    pub layout: u64,
    /// The case without its wave, name, description and end (`calm_case`): what a run must
    /// share with another to start its wave from the other's calm-water checkpoint.
    pub calm: u64,
    /// When the case's wave starts [s] (infinity without a wave).
    pub wave_start: f64,
}

/// The case as far as its calm water goes: before its wave starts a run is the same whatever
/// the wave, the name, the description or the end (the field is the bare current exactly:
/// effects/field.rs).
pub fn calm_case(case: &flume_schema::Case) -> flume_schema::Case {
    let mut c = case.clone();
    // The speed of sound a case leaves to its default depends on the wave's orbital speed:
    // the calm flume is the one with the speed the run uses.
    c.fluid.c0 = Some(case.c0());
    c.wave = None;
    c.name.clear();
    c.description.clear();
    c.time.end = 0.0;
    c
}

impl Fingerprint {
    pub fn of(case: &flume_schema::Case, particles: &ParticleSet) -> Fingerprint {
        Fingerprint {
            case: binfile::fingerprint(case),
            particles: binfile::fingerprint(particles),
            layout: binfile::fnv1a(crate::state::LAYOUT.as_bytes()),
            calm: binfile::fingerprint(&calm_case(case)),
            wave_start: case.resolved_wave().map_or(f64::INFINITY, |w| w.start),
        }
    }

    /// The fingerprint of a two-level run: its particles are both levels'.
    pub fn of_levels(
        case: &flume_schema::Case,
        coarse: &ParticleSet,
        fine: &ParticleSet,
    ) -> Fingerprint {
        Fingerprint {
            particles: binfile::fingerprint(&(coarse, fine)),
            ..Fingerprint::of(case, coarse)
        }
    }

    /// Whether a run of this fingerprint (`run`) may start from the checkpoint's (`self`) at
    /// time t as from calm water: the same flume, particles and layout, and neither wave
    /// started by t.
    pub fn calm_start(&self, run: &Fingerprint, t: f64) -> Result<(), String> {
        let mut d = Vec::new();
        if self.calm != run.calm {
            d.push(format!(
                "the flume differs from the one the checkpoint was made in, wave aside (fingerprint {:016x}, now {:016x})",
                self.calm, run.calm
            ));
        }
        d.extend(self.start_differences(run));
        let eps = 1e-9 * t.abs().max(1.0);
        if t > self.wave_start + eps {
            d.push(format!(
                "its own wave had started (at {} s) before the checkpoint's t = {t} s (run the calm water with --end a step or more before the wave's start: a run stops at its first step past --end)",
                self.wave_start
            ));
        }
        if t > run.wave_start + eps {
            d.push(format!(
                "this case's wave starts at {} s, before the checkpoint's t = {t} s: set [wave] start to {t} or later",
                run.wave_start
            ));
        }
        if d.is_empty() {
            Ok(())
        } else {
            Err(d.join("; "))
        }
    }

    /// What differs between the checkpoint's (`self`) and the run's, in words; empty if nothing.
    pub fn differences(&self, run: &Fingerprint) -> Vec<String> {
        let mut d = Vec::new();
        if self.case != run.case {
            d.push(format!(
                "the case differs from the one the checkpoint was made with (fingerprint {:016x}, now {:016x})",
                self.case, run.case
            ));
        }
        d.extend(self.start_differences(run));
        d
    }

    /// What differs in what both a resume and a calm-water start need the same: the particles
    /// the run started from and the state's layout.
    fn start_differences(&self, run: &Fingerprint) -> Vec<String> {
        let mut d = Vec::new();
        if self.particles != run.particles {
            d.push(format!(
                "the particle file differs from the one the checkpoint's run started from (fingerprint {:016x}, now {:016x})",
                self.particles, run.particles
            ));
        }
        if self.layout != run.layout {
            d.push("the particle state has another layout".to_string());
        }
        d
    }
}

/// The first multiple of `interval` after `time`: outputs fall on the interval's grid whatever
/// the time steps. Infinity for interval 0 (never).
pub fn next_multiple(time: f64, interval: f64) -> f64 {
    if interval > 0.0 {
        ((time / interval).floor() + 1.0) * interval
    } else {
        f64::INFINITY
    }
}

/// Everything needed to continue a run exactly where it stopped. The levels' states are
/// borrowed from the running solver for writing (no copy of every particle at each checkpoint)
/// and owned when read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint<'a> {
    pub case: String,
    pub fingerprint: Fingerprint,
    pub dp: f64,
    pub h: f64,
    pub time: f64,
    pub step: u64,
    pub particle_steps: f64,
    pub wall_before: f64,
    pub next_snapshot: f64,
    pub snapshots: u64,
    pub next_checkpoint: f64,
    /// One level, or two (coarse, fine: `[refine]`).
    pub levels: Vec<LevelSave<'a>>,
    /// Two levels: the levels' coupling (levels.rs) and the gauges' (effects/gauges.rs); empty
    /// for one.
    pub coupling: Vec<EffectState>,
}

/// A level's part of a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelSave<'a> {
    pub dt: DtStats,
    pub removed: u64,
    pub ledger: crate::solver::Ledger,
    pub state: Cow<'a, State>,
    pub effects: Vec<EffectState>,
    /// The stability checks' rows and scalars (checks.rs), empty without `[checks]`.
    pub checks: EffectState,
}

impl Checkpoint<'_> {
    pub fn write(&self, path: &Path) -> Result<()> {
        // The error names the file already.
        binfile::write(CHECKPOINT, path, self).map_err(|e| anyhow::anyhow!("writing {e}"))
    }
    pub fn read(path: &Path) -> Result<Checkpoint<'static>> {
        Ok(binfile::read(CHECKPOINT, path)?)
    }
}

/// The current state as a particle set, static data included (from the state, so created
/// particles have theirs too).
pub fn snapshot_set(s: &Solver) -> ParticleSet {
    let st = &s.state;
    let mut out = ParticleSet {
        dimension: if s.dim3 { 3 } else { 2 },
        dp: s.dp,
        h: s.kernel.h,
        ..Default::default()
    };
    for i in 0..st.len() {
        out.push(
            [st.x[i], st.y[i], st.z[i]],
            [st.vx[i] as f64, st.vy[i] as f64, st.vz[i] as f64],
            st.rho[i],
            st.mass[i] as f64,
            st.kind(i),
            st.body[i],
            st.normal[i].map(|c| c as f64),
            st.surface[i],
        );
    }
    out
}

/// The run folder's subfolder of snapshots: `snap_NNNNN.bin` and `.vtk`, `times.csv` (each
/// snapshot's index and time) and `run.pvd` (the VTK files as one ParaView time series).
pub const SNAPSHOTS: &str = "snapshots";

/// The snapshots folder's listing: `index,time_s`, one row a snapshot.
pub const SNAPSHOT_TIMES: &str = "times.csv";

/// A snapshot's file stem in the snapshots folder: `snap<suffix>_NNNNN` (the suffix names a
/// level of a two-level run, empty for one), or `<stem><suffix>` for an unindexed one.
pub fn snapshot_stem(stem: &str, suffix: &str, index: Option<u64>) -> String {
    match index {
        Some(k) => format!("{stem}{suffix}_{k:05}"),
        None => format!("{stem}{suffix}"),
    }
}

/// The snapshots listed in `folder/times.csv`, (index, time), in its order; empty without it.
pub fn snapshot_times(folder: &Path) -> Result<Vec<(u64, f64)>> {
    let times = folder.join(SNAPSHOT_TIMES);
    if !times.exists() {
        return Ok(Vec::new());
    }
    let t = flume_schema::csvio::Table::read(&times)?;
    let (k, at) = (t.f64_column("index")?, t.f64_column("time_s")?);
    Ok(k.iter().map(|&k| k as u64).zip(at).collect())
}

/// Writes snapshot `index` into `dir/snapshots/` and lists it in `times.csv` and, with VTK, in
/// `run.pvd`. Snapshot k forgets those listed from k on: a resumed run writes them again.
/// Two levels: each level's snap<suffix>_NNNNN.bin, and one VTK of both with their `level`.
pub fn write_indexed_snapshot(
    dir: &Path,
    index: u64,
    parts: &[Part<'_>],
    vtk: bool,
    markers: &[crate::effects::Marker],
) -> Result<()> {
    let folder = dir.join(SNAPSHOTS);
    std::fs::create_dir_all(&folder).with_context(|| format!("creating {}", folder.display()))?;
    write_snapshot(&folder, "snap", Some(index), parts, vtk)?;
    let s = parts[0].solver;
    let times = folder.join(SNAPSHOT_TIMES);
    let mut rows = snapshot_times(&folder)?;
    rows.retain(|r| r.0 < index);
    rows.push((index, s.time));
    write_atomic(&times, |w| {
        writeln!(w, "index,time_s")?;
        for (k, t) in &rows {
            writeln!(w, "{k},{t}")?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", times.display()))?;
    // A ParaView collection of the listed snapshots' `<prefix>_NNNNN.vtk` files.
    let collection = |prefix: &str, file: &str| -> Result<()> {
        let entries: Vec<(f64, String)> = rows
            .iter()
            .map(|&(k, t)| (t, format!("{prefix}_{k:05}.vtk")))
            .collect();
        let pvd = folder.join(file);
        write_atomic(&pvd, |w| flume_schema::vtk::write_collection(&entries, w))
            .with_context(|| format!("writing {}", pvd.display()))
    };
    if vtk {
        collection("snap", "run.pvd")?;
        if !markers.is_empty() {
            // The bodies' axes at the same times, a second series to open beside the first.
            let lines: Vec<_> = markers.iter().map(|m| (m.from, m.to, m.kind)).collect();
            let mut names: Vec<&str> = markers.iter().map(|m| m.name.as_str()).collect();
            names.dedup();
            let title = format!(
                "bodies {} at t = {} s: axes from the CG, kind 1 x, 2 y, 3 z",
                names.join(" "),
                s.time
            );
            let path = folder.join(format!("bodies_{index:05}.vtk"));
            write_atomic(&path, |w| flume_schema::vtk::write_lines(&title, &lines, w))
                .with_context(|| format!("writing {}", path.display()))?;
            collection("bodies", "bodies.pvd")?;
        }
    }
    Ok(())
}

/// `gauges.vtk`: where the case's gauges are, for ParaView beside the snapshots: an elevation
/// gauge as the vertical line it samples through the domain, a point gauge (pressure,
/// velocity, front) as a short vertical mark one dp tall at its point. Kind 1 elevation, 2
/// pressure, 3 front, 4 velocity.
pub fn write_gauges_vtk(dir: &Path, case: &flume_schema::Case) -> Result<()> {
    use flume_schema::case::GaugeKind;
    if case.gauge.is_empty() {
        return Ok(());
    }
    let (z0, z1) = (case.domain.z[0], case.domain.z[1]);
    let half = 0.5 * case.resolution.dp;
    let lines: Vec<([f64; 3], [f64; 3], u8)> = case
        .gauge
        .iter()
        .map(|g| {
            let at = |z: f64| [g.x, g.y, z];
            let z = g.z.unwrap_or(0.0);
            match g.kind {
                GaugeKind::Elevation => (at(z0), at(z1), 1),
                GaugeKind::Pressure => (at(z - half), at(z + half), 2),
                GaugeKind::Front => (at(z0), at(z0 + 2.0 * half), 3),
                GaugeKind::Velocity => (at(z - half), at(z + half), 4),
            }
        })
        .collect();
    let names: Vec<&str> = case.gauge.iter().map(|g| g.name.as_str()).collect();
    let title = format!(
        "gauges {} (kind 1 elevation, 2 pressure, 3 front, 4 velocity)",
        names.join(" ")
    );
    let path = dir.join("gauges.vtk");
    write_atomic(&path, |w| flume_schema::vtk::write_lines(&title, &lines, w))
        .with_context(|| format!("writing {}", path.display()))
}

/// Writes `STEM[_NNNNN].bin` and, if asked, `STEM[_NNNNN].vtk` (with pressure), the index
/// where one is given. Two levels: the fine level's `STEM_fine[_NNNNN].bin` too, and the VTK
/// holds both levels with a `level` field (0 coarse, 1 fine).
pub fn write_snapshot(
    dir: &Path,
    stem: &str,
    index: Option<u64>,
    parts: &[Part<'_>],
    vtk: bool,
) -> Result<()> {
    let name = |suffix: &str| snapshot_stem(stem, suffix, index);
    let mut all: Option<ParticleSet> = None;
    let (mut pressure, mut level) = (Vec::new(), Vec::new());
    for (k, part) in parts.iter().enumerate() {
        let s = part.solver;
        let set = snapshot_set(s);
        let bin = dir.join(format!("{}.bin", name(part.suffix)));
        set.write_bin(&bin)
            .map_err(|e| anyhow::anyhow!("writing {e}"))?;
        if vtk {
            pressure.extend(s.state.rho.iter().map(|&r| s.pressure(r)));
            level.extend(std::iter::repeat_n(k as f32, set.len()));
            match &mut all {
                None => all = Some(set),
                Some(a) => a.append(&set),
            }
        }
    }
    if let Some(set) = all {
        let path = dir.join(format!("{}.vtk", name("")));
        let mut extra: Vec<(&str, &[f32])> = vec![("pressure", &pressure)];
        if parts.len() > 1 {
            extra.push(("level", &level));
        }
        write_atomic(&path, |w| flume_schema::vtk::write(&set, &extra, w))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Writes each table into `dir`, atomically.
pub fn write_table_list<'a>(dir: &Path, tables: impl Iterator<Item = Table<'a>>) -> Result<()> {
    for t in tables {
        let path = dir.join(&t.file);
        write_atomic(&path, |w| {
            writeln!(w, "{}", csv_header(t.header))?;
            for r in t.rows {
                let cells: Vec<String> = r
                    .iter()
                    .map(|v| {
                        if v.is_finite() {
                            format!("{v}")
                        } else {
                            String::new()
                        }
                    })
                    .collect();
                writeln!(w, "{}", cells.join(","))?;
            }
            Ok(())
        })
        .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// A CSV header row, each name quoted where it needs to be (a comma or a quote in a gauge
/// name would otherwise split or break the column).
pub fn csv_header(names: &[String]) -> String {
    names
        .iter()
        .map(|n| {
            if n.contains([',', '"', '\n', '\r']) || n.trim() != n {
                format!("\"{}\"", n.replace('"', "\"\""))
            } else {
                n.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// Fields of the run log, in order.
pub struct RunLog<'a> {
    pub case: &'a str,
    pub status: &'a str,
    pub effects: Vec<String>,
    pub particles_initial: usize,
    pub particle_steps: f64,
    pub wall: f64,
    /// The effects' totals (open boundaries: crossings and the mass balance).
    pub totals: Vec<(String, String)>,
}

/// Writes the run log of `model` (two levels: the particles of both, the time shares summed
/// over them with the coupling's, the neighbours over both levels' fluid).
pub fn write_run_log(path: &Path, log: &RunLog, model: &Model) -> Result<()> {
    let s = model.lead();
    let parts = model.parts();
    let steps = s.step;
    let n = model.len();
    let mut timers = crate::timing::Timers::default();
    let (mut neighbours, mut fluid) = (0.0, 0usize);
    for p in &parts {
        timers.add(&p.solver.timers);
        let k = p.solver.state.count(crate::roles::Role::Fluid);
        neighbours += p.solver.mean_neighbours() * k as f64;
        fluid += k;
    }
    if let Some(d) = model.coupling_time() {
        timers.effects.push(("level_coupling".into(), d));
    }
    let mut f: Vec<(String, String)> = vec![
        ("case".into(), log.case.to_string()),
        ("status".into(), log.status.to_string()),
        ("dimension".into(), if s.dim3 { "3" } else { "2" }.into()),
        ("effects".into(), log.effects.join(";")),
        ("threads".into(), rayon::current_num_threads().to_string()),
        (
            "particles_initial".into(),
            log.particles_initial.to_string(),
        ),
        ("particles".into(), n.to_string()),
        ("removed".into(), model.removed().to_string()),
        ("steps".into(), steps.to_string()),
        ("simulated_time_s".into(), format!("{}", s.time)),
        (
            "dt_min_s".into(),
            if steps > 0 {
                format!("{}", s.dt.min)
            } else {
                String::new()
            },
        ),
        (
            "dt_mean_s".into(),
            if steps > 0 {
                format!("{}", s.dt.sum / steps as f64)
            } else {
                String::new()
            },
        ),
        (
            "dt_max_s".into(),
            if steps > 0 {
                format!("{}", s.dt.max)
            } else {
                String::new()
            },
        ),
        ("wall_time_s".into(), format!("{:.3}", log.wall)),
        (
            "particle_steps_per_s".into(),
            format!("{:.1}", log.particle_steps / log.wall.max(1e-9)),
        ),
        (
            "neighbours_per_fluid_particle".into(),
            format!("{:.2}", neighbours / fluid.max(1) as f64),
        ),
        ("force_evaluations".into(), s.timers.evaluations.to_string()),
    ];
    // Peak resident memory of the process so far, and per particle (docs/performance.md).
    if let Some(rss) = crate::timing::peak_rss_bytes() {
        f.push(("peak_rss_bytes".into(), format!("{rss:.0}")));
        f.push((
            "bytes_per_particle".into(),
            format!("{:.1}", rss / n.max(1) as f64),
        ));
    }
    for (name, secs, share) in timers.breakdown() {
        f.push((format!("time_{name}_s"), format!("{secs:.4}")));
        f.push((format!("share_{name}"), format!("{share:.4}")));
    }
    f.extend(log.totals.iter().cloned());
    let refs: Vec<(&str, String)> = f.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    flume_schema::csvio::write_record(path, &refs)
        .with_context(|| format!("writing {}", path.display()))
}
