//! Bad input, fuzzed (issue "Hard cases stay stable, nothing is lost, bad input is refused"):
//! property tests that mutate a valid example of every file a stage reads (flipped, overwritten,
//! inserted, deleted and duplicated bytes, truncation, numbers swapped for extreme or non-finite
//! ones) and feed it to that file's reader. No input may panic, hang (each read must end within
//! a second) or allocate without bound (the binary readers check the payload's length against
//! the file before decoding, and bincode's sequences grow only with the bytes actually there);
//! each refusal is one line that names the file. cargo-fuzz needs a nightly compiler, so this is
//! proptest on the stable one: `make test` runs 64 mutations per reader, `make fuzz` many more
//! (FUZZ_CASES). proptest keeps the seed of any failure in tests/fuzz.proptest-regressions,
//! which is committed (the corpus of what failed once), and each failure found got its own
//! regression test below.
//!
//! The seeds are made by the tools themselves (the shipped cases, a gencase scene, a wavegen
//! grid, a short sph run), so they follow the formats as they change.

mod common;

use flume_schema::Case;
use flume_schema::body::{HeavePitch, PrescribedMotion};
use flume_schema::csvio::{Quantities, Table};
use flume_schema::inlet::InletGrid;
use flume_schema::mesh::Mesh;
use flume_schema::particles::ParticleSet;
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use sph::output::Checkpoint;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        // Each failing case is shrunk: bounded, so that a failure is reported in seconds.
        max_shrink_iters: 200,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "tests/fuzz.proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

/// One edit of a byte string; positions and lengths are fractions of its length, so one
/// strategy serves every seed.
#[derive(Debug, Clone)]
enum Edit {
    Flip {
        at: f64,
        bit: u8,
    },
    Overwrite {
        at: f64,
        byte: u8,
    },
    Insert {
        at: f64,
        bytes: Vec<u8>,
    },
    Delete {
        at: f64,
        len: f64,
    },
    Duplicate {
        at: f64,
        len: f64,
    },
    Truncate {
        at: f64,
    },
    /// Replaces the n-th number in the text with another (text formats).
    Number {
        nth: usize,
        with: String,
    },
}

fn edit() -> impl Strategy<Value = Edit> {
    let frac = 0.0..1.0f64;
    let numbers = prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("1e308".to_string()),
        Just("-1e-320".to_string()),
        Just("18446744073709551616".to_string()),
        Just("1e1000".to_string()),
        any::<f64>().prop_map(|v| format!("{v}")),
        any::<i64>().prop_map(|v| format!("{v}")),
    ];
    prop_oneof![
        (frac.clone(), 0u8..8).prop_map(|(at, bit)| Edit::Flip { at, bit }),
        (frac.clone(), any::<u8>()).prop_map(|(at, byte)| Edit::Overwrite { at, byte }),
        (frac.clone(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, bytes)| Edit::Insert { at, bytes }),
        (frac.clone(), 0.0..0.2f64).prop_map(|(at, len)| Edit::Delete { at, len }),
        (frac.clone(), 0.0..0.2f64).prop_map(|(at, len)| Edit::Duplicate { at, len }),
        frac.clone().prop_map(|at| Edit::Truncate { at }),
        (0usize..400, numbers).prop_map(|(nth, with)| Edit::Number { nth, with }),
    ]
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 1..6)
}

fn apply(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = seed.to_vec();
    let pos = |b: &Vec<u8>, at: f64| ((at * b.len() as f64) as usize).min(b.len());
    for e in edits {
        match e {
            Edit::Flip { at, bit } => {
                let i = pos(&b, *at);
                if i < b.len() {
                    b[i] ^= 1 << bit;
                }
            }
            Edit::Overwrite { at, byte } => {
                let i = pos(&b, *at);
                if i < b.len() {
                    b[i] = *byte;
                }
            }
            Edit::Insert { at, bytes } => {
                let i = pos(&b, *at);
                b.splice(i..i, bytes.iter().copied());
            }
            Edit::Delete { at, len } => {
                let i = pos(&b, *at);
                let n = ((len * b.len() as f64) as usize).min(b.len() - i);
                b.drain(i..i + n);
            }
            Edit::Duplicate { at, len } => {
                let i = pos(&b, *at);
                let n = ((len * b.len() as f64) as usize).min(b.len() - i);
                let copy: Vec<u8> = b[i..i + n].to_vec();
                b.splice(i..i, copy);
            }
            Edit::Truncate { at } => {
                let i = pos(&b, *at);
                b.truncate(i);
            }
            Edit::Number { nth, with } => {
                let text = String::from_utf8_lossy(&b).into_owned();
                let spans = number_spans(&text);
                if !spans.is_empty() {
                    let (s, e) = spans[nth % spans.len()];
                    b = format!("{}{with}{}", &text[..s], &text[e..]).into_bytes();
                }
            }
        }
    }
    b
}

/// Byte spans of the decimal numbers in `text`.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let s = i;
            while i < bytes.len()
                && (bytes[i].is_ascii_digit() || matches!(bytes[i], b'.' | b'e' | b'E' | b'-'))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// The reader's verdict on one input: it returned within a second, and a refusal is one line
/// that names the file.
fn judged<T, E: std::fmt::Display>(file: &Path, read: impl FnOnce() -> Result<T, E>) {
    let start = Instant::now();
    let result = read();
    let took = start.elapsed();
    assert!(
        took < Duration::from_secs(1),
        "{} took {took:?}",
        file.display()
    );
    if let Err(e) = result {
        let msg = e.to_string();
        assert!(!msg.contains('\n'), "not one line: {msg:?}");
        let name = file.file_name().unwrap().to_string_lossy();
        assert!(msg.contains(&*name), "does not name {name}: {msg:?}");
    }
}

/// Writes `bytes` to `name` in a fresh temporary folder (kept alive by the returned guard).
fn as_file(name: &str, bytes: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    (dir, path)
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The seeds, made once: the files of a small open flume with a floating box, from the tools.
struct Seeds {
    cases: Vec<(String, Vec<u8>)>,
    particles: Vec<u8>,
    particles_csv: Vec<u8>,
    inlet: Vec<u8>,
    inlet_csv: Vec<u8>,
    checkpoint: Vec<u8>,
    body_csv: Vec<u8>,
    mass_csv: Vec<u8>,
    summary_csv: Vec<u8>,
    stl_ascii: Vec<u8>,
    stl_binary: Vec<u8>,
}

fn seeds() -> &'static Seeds {
    static SEEDS: OnceLock<Seeds> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut cases = Vec::new();
        for dir in [repo().join("cases"), repo().join("cases/stability")] {
            let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect();
            paths.sort();
            for p in paths {
                cases.push((
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
        let root = tempfile::tempdir().unwrap();
        let stl = common::box_stl(root.path(), [-0.06, -0.1, -0.03], [0.06, 0.1, 0.03]);
        let text = "version = 1\nname = \"seed\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.5\n\
                    [fluid]\nc0 = 25.0\n[domain]\nx = [0.0, 0.8]\nz = [-0.2, 0.1]\n[time]\nend = 1.0\n\
                    [output]\ngauge_interval = 0.002\n[walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\n\
                    [wave]\nperiod = 0.5\nheight = 0.03\n[current]\nu0 = 0.5\n\
                    [inlet]\nlength = 0.07\ngrid_nt = 8\n[outlet]\nlength = 0.07\n\
                    [[body]]\nname = \"box\"\nstl = \"box.stl\"\nmass = 3.6\ncog = [0.0, 0.0, 0.0]\n\
                    inertia = [0.1, 0.005, 0.1]\ndof = [\"heave\", \"pitch\"]\nposition = [0.4, 0.0, 0.0]\n";
        let case_path = root.path().join("seed.toml");
        std::fs::write(&case_path, text).unwrap();
        let case = Case::load(&case_path).unwrap();
        let set = common::particles_with_body(&case, &stl);
        let dir = root.path().join("run");
        std::fs::create_dir_all(&dir).unwrap();
        set.write_bin(&dir.join("particles.bin")).unwrap();
        let mut pcsv = Vec::new();
        set.write_csv(&mut pcsv).unwrap();
        let grid = wavegen::generate(&case).unwrap().grid.unwrap();
        grid.write_bin(&dir.join("inlet.bin")).unwrap();
        let mut icsv = Vec::new();
        grid.write_csv(&mut icsv).unwrap();
        common::ok(common::sph(&case_path, &dir, &["--max-steps", "20"]));
        let read = |f: &str| std::fs::read(dir.join(f)).unwrap();
        let mesh = Mesh::read(&stl).unwrap();
        let bin = root.path().join("box_binary.stl");
        gencase::write_stl(&bin, &mesh).unwrap();
        Seeds {
            cases,
            particles: read("particles.bin"),
            particles_csv: pcsv,
            inlet: read("inlet.bin"),
            inlet_csv: icsv,
            checkpoint: read("checkpoint.bin"),
            body_csv: read("body_box.csv"),
            mass_csv: read("mass.csv"),
            summary_csv: {
                let p = root.path().join("summary.csv");
                flume_schema::csvio::write_record(
                    &p,
                    &[("dp_m", "0.02".into()), ("particles", "1234".into())],
                )
                .unwrap();
                std::fs::read(p).unwrap()
            },
            stl_ascii: std::fs::read(&stl).unwrap(),
            stl_binary: std::fs::read(&bin).unwrap(),
        }
    })
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn case_files(k in 0usize..64, e in edits()) {
        let s = seeds();
        let (name, seed) = &s.cases[k % s.cases.len()];
        let text = String::from_utf8_lossy(&apply(seed, &e)).into_owned();
        let path = repo().join("cases").join(name);
        judged(&path, || Case::from_str_at(&text, &path));
    }

    #[test]
    fn stl_meshes(binary in any::<bool>(), e in edits()) {
        let s = seeds();
        let seed = if binary { &s.stl_binary } else { &s.stl_ascii };
        let (_d, path) = as_file("hull.stl", &apply(seed, &e));
        judged(&path, || gencase::load_surface(&path, false).map_err(|e| format!("{e:#}")));
    }

    #[test]
    fn particle_files(csv in any::<bool>(), e in edits()) {
        let s = seeds();
        let (seed, name) = if csv { (&s.particles_csv, "particles.csv") } else { (&s.particles, "particles.bin") };
        let (_d, path) = as_file(name, &apply(seed, &e));
        judged(&path, || ParticleSet::read(&path));
    }

    #[test]
    fn inlet_grids(csv in any::<bool>(), e in edits(), x in 0.0..1.0f64, z in 0.0..1.0f64, t in -10.0..10.0f64) {
        let s = seeds();
        let (seed, name) = if csv { (&s.inlet_csv, "inlet.csv") } else { (&s.inlet, "inlet.bin") };
        let (_d, path) = as_file(name, &apply(seed, &e));
        judged(&path, || InletGrid::read(&path).map(|g| {
            // A grid that reads is one sph can look up anywhere on it without a panic.
            let (x0, x1) = (g.x[0], g.x[g.nx() - 1]);
            let (z0, z1) = (g.z[0], g.z[g.nz() - 1]);
            let (xs, zs) = (x0 + x * (x1 - x0), z0 + z * (z1 - z0));
            let _ = g.eta_at(xs, t);
            let _ = g.velocity_at(xs, zs, t);
        }));
    }

    #[test]
    fn checkpoints(e in edits()) {
        let (_d, path) = as_file("checkpoint.bin", &apply(&seeds().checkpoint, &e));
        judged(&path, || Checkpoint::read(&path).map_err(|e| format!("{e:#}")));
    }

    #[test]
    fn csv_tables(which in 0usize..4, e in edits()) {
        let s = seeds();
        match which {
            0 => {
                let (_d, path) = as_file("body_box.csv", &apply(&s.body_csv, &e));
                judged(&path, || HeavePitch::read(&path));
            }
            1 => {
                let (_d, path) = as_file("motion.csv", &apply(&s.body_csv, &e));
                judged(&path, || PrescribedMotion::read(&path));
            }
            2 => {
                let (_d, path) = as_file("mass.csv", &apply(&s.mass_csv, &e));
                judged(&path, || Table::read(&path).and_then(|t| t.f64_column("imbalance_kg")));
            }
            _ => {
                let (_d, path) = as_file("summary.csv", &apply(&s.summary_csv, &e));
                judged(&path, || Quantities::read(&path).and_then(|q| q.f64("dp_m")));
            }
        }
    }
}
