//! What `sph` steps: one solver with its effects, or the two levels of a case with `[refine]`
//! (levels.rs), each with its effects. The run loop (lib.rs) sees the levels as a list of
//! parts, one or two, and writes, checks, saves and restores each the same way.

use crate::checks::Checks;
use crate::effects::gauges::LevelGauges;
use crate::effects::{self, Effect, EffectState};
use crate::levels::Levels;
use crate::output::{Fingerprint, LevelSave};
use crate::solver::{BlowUp, Solver};
use anyhow::{Context, Result, anyhow, bail};
use flume_schema::Case;
use flume_schema::particles::ParticleSet;
use gencase::refine::{Interface, buffer_depth, fine_case};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// The names of the levels of a two-level run, and the suffix of each one's files
/// (particles_fine.bin, snap_fine_NNNNN.bin, checks_fine.csv); one level has no suffix.
pub const LEVELS: [(&str, &str); 2] = [("coarse", ""), ("fine", "_fine")];

pub enum Model {
    One {
        solver: Box<Solver>,
        effects: Vec<Box<dyn Effect>>,
    },
    Two {
        levels: Box<Levels>,
        /// The case's gauges, each read on its level (None without gauges).
        gauges: Option<Box<LevelGauges>>,
    },
}

/// A level as the run loop sees it.
pub struct Part<'a> {
    pub solver: &'a Solver,
    pub effects: &'a [Box<dyn Effect>],
    /// The suffix of its files: "" (one level, or the coarse one) or "_fine".
    pub suffix: &'static str,
}

/// The model of a run and the particles it started from.
pub struct Loaded {
    pub model: Model,
    pub initial: Vec<ParticleSet>,
    pub fingerprint: Fingerprint,
}

/// Reads a particle file and checks it was made for `case`'s resolution.
fn read_level(case: &Case, file: &Path, case_path: &Path, dir: &Path) -> Result<ParticleSet> {
    let set = ParticleSet::read(file).with_context(|| {
        format!(
            "reading the particles (run gencase {} -o {} first)",
            case_path.display(),
            dir.display()
        )
    })?;
    if (set.dp - case.resolution.dp).abs() > 1e-12 * case.resolution.dp
        || (set.h - case.h()).abs() > 1e-9 * case.h()
        || set.dimension != case.dimension
    {
        bail!(
            "{}: made for {}D, dp = {}, h = {}, but the case asks for {}D, dp = {}, h = {}: run gencase again with the same resolution",
            file.display(),
            set.dimension,
            set.dp,
            set.h,
            case.dimension,
            case.resolution.dp,
            case.h()
        );
    }
    Ok(set)
}

impl Model {
    /// The model of `case` from the particle files in `dir` (`particles` names the one level's
    /// or the coarse level's file; the fine level's is beside it, its name with _fine).
    pub fn load(
        case: &Case,
        case_path: &Path,
        dir: &Path,
        particles: Option<PathBuf>,
    ) -> Result<Loaded> {
        let pfile = particles.unwrap_or_else(|| dir.join("particles.bin"));
        let initial = read_level(case, &pfile, case_path, dir)?;
        let Some(iface) = Interface::of(case) else {
            let mut solver =
                Solver::new(case, &initial).with_context(|| pfile.display().to_string())?;
            let effects = effects::assemble(case, &solver, dir)?;
            solver.name_effects(&effects);
            let fingerprint = Fingerprint::of(case, &initial);
            return Ok(Loaded {
                model: Model::One {
                    solver: Box::new(solver),
                    effects,
                },
                initial: vec![initial],
                fingerprint,
            });
        };
        if case.checks.as_ref().is_some_and(|c| c.energy) {
            bail!(
                "{}: [checks] energy = true with [refine]: each level's energy alone is not bounded (the levels exchange it through the interface) and their sum without the buffers is not computed; set energy = false",
                case_path.display()
            );
        }
        let fine_file = fine_name(&pfile);
        let fc = fine_case(case);
        let fine = read_level(&fc, &fine_file, case_path, dir)?;
        let cs = Solver::new(case, &initial).with_context(|| pfile.display().to_string())?;
        let fs = Solver::new(&fc, &fine).with_context(|| fine_file.display().to_string())?;
        // The coarse level has no bodies (gencase puts them in the fine one) and the open
        // boundaries; the fine level neither open boundary; the gauges read both (LevelGauges).
        let mut coarse_case = case.clone();
        coarse_case.body.clear();
        coarse_case.gauge.clear();
        let mut fine_effects_case = fc.clone();
        fine_effects_case.inlet = None;
        fine_effects_case.outlet = None;
        fine_effects_case.gauge.clear();
        let ce = effects::assemble(&coarse_case, &cs, dir)?;
        let fe = effects::assemble(&fine_effects_case, &fs, dir)?;
        let depths = [buffer_depth(case), buffer_depth(&fc)];
        let gauges = if case.gauge.is_empty() {
            None
        } else {
            Some(Box::new(LevelGauges::new(
                case,
                [case.resolution.dp, fc.resolution.dp],
                &iface,
                depths[1],
            )?))
        };
        let mut levels = Levels::new(iface, (cs, ce), (fs, fe), depths);
        levels.record_every(case.output.gauge_interval);
        if let Some(r) = &case.refine {
            levels.configure(r);
        }
        for l in [&mut levels.coarse, &mut levels.fine] {
            l.solver.name_effects(&l.effects);
        }
        let fingerprint = Fingerprint::of_levels(case, &initial, &fine);
        Ok(Loaded {
            model: Model::Two {
                levels: Box::new(levels),
                gauges,
            },
            initial: vec![initial, fine],
            fingerprint,
        })
    }

    pub fn parts(&self) -> Vec<Part<'_>> {
        match self {
            Model::One { solver, effects } => vec![Part {
                solver,
                effects,
                suffix: LEVELS[0].1,
            }],
            Model::Two { levels, .. } => vec![
                Part {
                    solver: &levels.coarse.solver,
                    effects: &levels.coarse.effects,
                    suffix: LEVELS[0].1,
                },
                Part {
                    solver: &levels.fine.solver,
                    effects: &levels.fine.effects,
                    suffix: LEVELS[1].1,
                },
            ],
        }
    }

    fn parts_mut(&mut self) -> Vec<(&mut Solver, &mut Vec<Box<dyn Effect>>)> {
        match self {
            Model::One { solver, effects } => vec![(solver, effects)],
            Model::Two { levels, .. } => {
                let Levels { coarse, fine, .. } = &mut **levels;
                vec![
                    (&mut coarse.solver, &mut coarse.effects),
                    (&mut fine.solver, &mut fine.effects),
                ]
            }
        }
    }

    /// The solver whose clock and step count the run follows: the fine level's (both levels
    /// reach each step's end together; with multiple time stepping the coarse one in fewer
    /// steps).
    pub fn lead(&self) -> &Solver {
        match self {
            Model::One { solver, .. } => solver,
            Model::Two { levels, .. } => &levels.fine.solver,
        }
    }

    pub fn time(&self) -> f64 {
        self.lead().time
    }

    /// The lead solver's timers, where the run loop counts its checks and output.
    pub fn timers_mut(&mut self) -> &mut crate::timing::Timers {
        match self {
            Model::One { solver, .. } => &mut solver.timers,
            Model::Two { levels, .. } => &mut levels.fine.solver.timers,
        }
    }

    pub fn step(&self) -> u64 {
        self.lead().step
    }

    /// Particles of every level.
    pub fn len(&self) -> usize {
        self.parts().iter().map(|p| p.solver.state.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Each level's particles and steps (for `work_since`; a one-level model's second is zero).
    pub fn work(&self) -> [(f64, u64); 2] {
        let mut w = [(0.0, 0); 2];
        for (k, p) in self.parts().iter().enumerate() {
            w[k] = (p.solver.state.len() as f64, p.solver.step);
        }
        w
    }

    /// The particle-steps done since `work` gave `before`: each level's particles times its own
    /// steps (with multiple time stepping the fine level steps more often than the coarse).
    pub fn work_since(&self, before: [(f64, u64); 2]) -> f64 {
        self.parts()
            .iter()
            .zip(before)
            .map(|(p, (n, s))| n * (p.solver.step - s) as f64)
            .sum()
    }

    /// Particles removed, every level.
    pub fn removed(&self) -> u64 {
        self.parts().iter().map(|p| p.solver.removed).sum()
    }

    /// One step (of both levels: with the smaller of their time steps, or the coarse level's
    /// one and the fine level's substeps). Returns dt (the coarse level's).
    pub fn advance(&mut self) -> Result<f64, BlowUp> {
        match self {
            Model::One { solver, effects } => solver.advance(effects),
            Model::Two { levels, gauges } => {
                let dt = levels.advance()?;
                if let Some(g) = gauges {
                    g.after_step(&levels.coarse.solver, &levels.fine.solver);
                }
                Ok(dt)
            }
        }
    }

    /// Every level's state for a checkpoint, and the coupling's (the levels' and the gauges').
    pub fn save(&self, checks: &[Checks]) -> (Vec<LevelSave<'_>>, Vec<EffectState>) {
        let levels = self
            .parts()
            .iter()
            .enumerate()
            .map(|(k, p)| LevelSave {
                dt: p.solver.dt,
                removed: p.solver.removed,
                ledger: p.solver.ledger,
                state: Cow::Borrowed(&p.solver.state),
                effects: p.effects.iter().map(|e| e.save()).collect(),
                checks: checks.get(k).map(|c| c.save()).unwrap_or_default(),
            })
            .collect();
        let coupling = match self {
            Model::One { .. } => Vec::new(),
            Model::Two { levels, gauges } => {
                vec![
                    levels.save(),
                    gauges.as_ref().map(|g| g.save()).unwrap_or_default(),
                ]
            }
        };
        (levels, coupling)
    }

    /// Whether a checkpoint's levels fit this model (counts of levels and effects, states whole);
    /// why not in words.
    pub fn fits(&self, levels: &[LevelSave<'_>], coupling: &[EffectState]) -> Result<(), String> {
        let parts = self.parts();
        if levels.len() != parts.len() {
            return Err(format!(
                "it holds {} levels for the run's {}",
                levels.len(),
                parts.len()
            ));
        }
        for (l, p) in levels.iter().zip(&parts) {
            if l.effects.len() != p.effects.len() || !l.state.consistent() {
                return Err(format!(
                    "it holds {} effects' states for the run's {}",
                    l.effects.len(),
                    p.effects.len()
                ));
            }
        }
        let want = if parts.len() == 2 { 2 } else { 0 };
        if coupling.len() != want {
            return Err(format!(
                "it holds {} coupling states for the run's {want}",
                coupling.len()
            ));
        }
        Ok(())
    }

    /// Puts a checkpoint's levels back (after `fits`), at time `time` and step `step`.
    pub fn restore(
        &mut self,
        time: f64,
        step: u64,
        levels: Vec<LevelSave<'_>>,
        coupling: Vec<EffectState>,
        checks: &mut [Checks],
    ) -> Result<()> {
        for (k, ((solver, effects), l)) in self.parts_mut().into_iter().zip(levels).enumerate() {
            solver.restore_state(l.state.into_owned());
            solver.time = time;
            solver.step = step;
            solver.dt = l.dt;
            solver.removed = l.removed;
            solver.ledger = l.ledger;
            for (e, s) in effects.iter_mut().zip(l.effects) {
                e.restore(s);
            }
            if let Some(c) = checks.get_mut(k) {
                c.restore(l.checks);
            }
        }
        if let Model::Two { levels, gauges } = self {
            let mut c = coupling.into_iter();
            levels
                .restore(&c.next().unwrap_or_default())
                .map_err(|e| anyhow!("the checkpoint's coupling does not fit the levels: {e}"))?;
            if let Some(g) = gauges {
                g.restore(c.next().unwrap_or_default());
            }
        }
        Ok(())
    }

    /// The effects' marks for the snapshots, every level.
    pub fn markers(&self) -> Vec<effects::Marker> {
        self.parts()
            .iter()
            .flat_map(|p| p.effects.iter().flat_map(|e| e.markers()))
            .collect()
    }

    /// The effects' totals for the run log, every level (a level's own prefixed by its name),
    /// and the levels' exchange.
    pub fn totals(&self) -> Vec<(String, String)> {
        let mut out = Vec::new();
        let two = matches!(self, Model::Two { .. });
        for (k, p) in self.parts().iter().enumerate() {
            let prefix = if two {
                format!("{}_", LEVELS[k].0)
            } else {
                String::new()
            };
            for e in p.effects.iter() {
                out.extend(
                    e.totals()
                        .into_iter()
                        .map(|(n, v)| (format!("{prefix}{n}"), v)),
                );
            }
        }
        if let Model::Two { levels, .. } = self {
            for (name, l) in [("coarse", &levels.coarse), ("fine", &levels.fine)] {
                let t = &l.tally;
                out.push((
                    format!("{name}_particles"),
                    l.solver.state.len().to_string(),
                ));
                out.push((format!("{name}_steps"), l.solver.step.to_string()));
                out.push((format!("{name}_became_fluid"), t.became_fluid.to_string()));
                out.push((format!("{name}_became_buffer"), t.became_buffer.to_string()));
                out.push((format!("{name}_buffer_created"), t.created.to_string()));
                out.push((format!("{name}_buffer_removed"), t.removed.to_string()));
            }
            let m = levels.fluid_mass();
            out.push(("fluid_mass".into(), format!("{}", m[0] + m[1])));
            out.push((
                "conversion_imbalance".into(),
                format!("{}", levels.imbalance),
            ));
            for (name, side) in levels.side_names().into_iter().zip(&levels.sides) {
                out.push((
                    format!("flux_correction_{name}"),
                    format!("{}", side.correction),
                ));
            }
        }
        out
    }

    /// Every level's effect tables, the stability checks' (checks.csv, checks_fine.csv) and the
    /// two-level gauges', into `dir`.
    pub fn write_tables(&self, dir: &Path, checks: &[Checks]) -> Result<()> {
        for (k, p) in self.parts().iter().enumerate() {
            let tables = p.effects.iter().flat_map(|e| e.tables());
            let chk = checks.get(k).map(|c| c.table(p.suffix));
            crate::output::write_table_list(dir, tables.chain(chk))?;
        }
        if let Model::Two { levels, gauges } = self {
            let tables = gauges.iter().map(|g| g.table());
            crate::output::write_table_list(dir, tables.chain(std::iter::once(levels.table())))?;
        }
        Ok(())
    }

    /// The coupling's wall time (two levels), for the run log.
    pub fn coupling_time(&self) -> Option<std::time::Duration> {
        match self {
            Model::One { .. } => None,
            Model::Two { levels, .. } => Some(levels.coupling_time),
        }
    }
}

/// The fine level's particle file beside `coarse`: particles.bin -> particles_fine.bin.
pub fn fine_name(coarse: &Path) -> PathBuf {
    let stem = coarse
        .file_stem()
        .map_or("particles".into(), |s| s.to_string_lossy().into_owned());
    let ext = coarse
        .extension()
        .map_or("bin".into(), |s| s.to_string_lossy().into_owned());
    coarse.with_file_name(format!("{stem}{}.{ext}", LEVELS[1].1))
}
