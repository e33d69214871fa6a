//! `gencase near-field` on the paper's cases: the flume laid out as docs/near_field.md says, the
//! written cases valid and particleised, and the refusals of a flume that cannot hold its hull.

use flume_schema::Case;
use flume_schema::case::Integrator;
use gencase::near_field::HullAtRest;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn gencase(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gencase"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// When a near-field case should end: the wave at full height, its front from the inlet's plane
/// past `x` at U0 plus the deep-water group velocity, then `periods` encounter periods.
fn end_after(c: &Case, x: f64, periods: f64) -> f64 {
    let w = c.resolved_wave().unwrap();
    let u0 = c.current_u0();
    let t_enc = 2.0 * std::f64::consts::PI / w.omega_enc(u0);
    let front = (x - c.inlet.as_ref().unwrap().length) / (u0 + 0.5 * w.omega_gen / w.kappa);
    w.full_from() + front + periods * t_enc
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `gencase near-field CASES... -o OUT FLAGS...`.
fn near_field(cases: &[&Path], out: &Path, flags: &[&str]) -> (bool, String) {
    let mut args = vec!["near-field"];
    args.extend(cases.iter().map(|c| s(c)));
    args.extend(["-o", s(out)]);
    args.extend(flags);
    gencase(&args)
}

/// The text of the repository's case `name` with its hull's STL path made absolute, so it can
/// be written elsewhere with a section added.
fn source_text(name: &str) -> String {
    std::fs::read_to_string(root().join(format!("cases/{name}.toml")))
        .unwrap()
        .replace(
            "hull/c2s_parametric.stl",
            s(&root().join("cases/hull/c2s_parametric.stl")),
        )
}

#[test]
fn the_near_field_of_two_paper_cases_is_one_flume_laid_out_as_documented() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("near");
    let (c1, c3) = (
        root().join("cases/case1.toml"),
        root().join("cases/case3.toml"),
    );
    let dp = 0.035;
    let (ok, err) = gencase(&["near-field", s(&c1), s(&c3), "-o", s(&out), "--dp", "0.035"]);
    assert!(ok, "{err}");
    let n1 = Case::load(&out.join("case1.toml")).unwrap();
    let n3 = Case::load(&out.join("case3.toml")).unwrap();
    // One flume for both: the same box and zones.
    assert_eq!(n1.domain.x, n3.domain.x);
    assert_eq!(n1.domain.y, n3.domain.y);
    assert_eq!(n1.domain.z, n3.domain.z);
    let src = Case::load(&c1).unwrap();
    let hull = HullAtRest::of(&src).unwrap();
    let near = HullAtRest::of(&n1).unwrap();
    // The hull keeps its shape, its height and its attitude; it only moves along x.
    assert!((near.x_transom - near.x_bow - (hull.x_transom - hull.x_bow)).abs() < 1e-9);
    assert!((near.draft - hull.draft).abs() < 1e-12 && (near.top - hull.top).abs() < 1e-12);
    assert_eq!(n1.body[0].rotation, src.body[0].rotation);
    assert_eq!(n1.body[0].position[1..], src.body[0].position[1..]);
    // The defaults of docs/near_field.md, each rounded to 0.1 mm or up to a whole dp.
    let l = hull.l_wl;
    let buffer = n1.inlet.as_ref().unwrap().length;
    assert!(buffer >= 2.0 * n1.h() && buffer >= 0.15);
    let zones = &n1.relaxation;
    let wave = &zones[0];
    assert_eq!(
        (wave.from, wave.peak),
        (buffer, flume_schema::case::ZoneEnd::From)
    );
    assert!((wave.to - buffer - 0.4 * l).abs() < 1e-4);
    assert_eq!((wave.psi, wave.beta), (0.5, 2.0));
    assert!(
        (near.x_bow - wave.to - 0.1 * l).abs() < 2e-4,
        "bow at {}",
        near.x_bow
    );
    let current = &zones[1];
    assert!((current.from - near.x_transom - 1.1 * l).abs() < 2e-4);
    assert!((current.to - current.from - 0.5 * l).abs() < 2e-4);
    let x1 = n1.domain.x[1];
    assert!(x1 >= current.to + buffer - 1e-9 && x1 < current.to + buffer + dp);
    // Depth: twice the longest wave's 1/kappa (case 1), up to a whole dp; its lowest 0.3 / kappa
    // a wave zone under the open water between the inlet and the current zone.
    let kappa = src.resolved_wave().unwrap().kappa;
    let depth = -n1.domain.z[0];
    assert!(
        depth >= 2.0 / kappa - 1e-9 && depth < 2.0 / kappa + dp,
        "{depth}"
    );
    let bottom = &zones[2];
    assert_eq!(bottom.axis, flume_schema::case::Axis::Z);
    assert!((bottom.to - bottom.from - 0.3 / kappa).abs() < 1e-4);
    assert_eq!(bottom.x_range, Some([buffer, current.from]));
    // The sides: the centre plane and a mirror 1.5 beams out, in whole dp.
    let w = n1.domain.y.unwrap()[1];
    assert!(n1.symmetry_y0 && n1.mirror_y_max && !n1.periodic_y);
    assert!(w >= 1.5 * hull.beam - 1e-9 && w < 1.5 * hull.beam + dp);
    for v in [x1, w, depth, n1.domain.z[1] - n1.domain.z[0]] {
        assert!(
            ((v / dp).round() - v / dp).abs() < 1e-6,
            "{v} is not whole dp"
        );
    }
    // The speed of sound: the paper's cases name theirs (45 m/s), which each near field keeps
    // (a source that leaves it to its default gets the flume's own: near_field::share_c0).
    assert_eq!((n1.fluid.c0, n3.fluid.c0), (Some(45.0), Some(45.0)));
    // What was written makes particles, the hull's half among them.
    let (ok, err) = gencase(&[
        s(&out.join("case3.toml")),
        "-o",
        s(&dir.path().join("p3")),
        "--no-vtk",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("body hull:"), "{err}");
}

#[test]
fn a_calm_water_start_writes_the_calm_case_and_each_case_ends_after_its_periods() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("near");
    let (c1, c3) = (
        root().join("cases/case1.toml"),
        root().join("cases/case3.toml"),
    );
    let args = |start: &str| {
        vec![
            "near-field".to_string(),
            s(&c1).into(),
            s(&c3).into(),
            "-o".into(),
            s(&out).into(),
            "--dp".into(),
            "0.035".into(),
            "--wave-start".into(),
            start.into(),
            "--ramp".into(),
            "0.5".into(),
            "--periods".into(),
            "5".into(),
        ]
    };
    fn strs(v: &[String]) -> Vec<&str> {
        v.iter().map(|a| a.as_str()).collect()
    }
    let a = args("2.0");
    let (ok, err) = gencase(&strs(&a));
    assert!(ok, "{err}");
    let calm = Case::load(&out.join("calm.toml")).unwrap();
    let n1 = Case::load(&out.join("case1.toml")).unwrap();
    let n3 = Case::load(&out.join("case3.toml")).unwrap();
    // The calm water is case 1's flume, wave and all, stopped 0.01 s before the waves start.
    assert_eq!(calm.name, "calm");
    assert!((calm.time.end - 1.99).abs() < 1e-9, "{}", calm.time.end);
    assert_eq!(calm.resolved_wave(), n1.resolved_wave());
    let same =
        |a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| format!("{a:?}") == format!("{b:?}");
    assert!(same(&calm.body, &n1.body) && same(&calm.relaxation, &n1.relaxation));
    assert!(same(&calm.domain, &n1.domain) && same(&calm.inlet, &n1.inlet));
    // Each case: full height at 2.5 s, its front past the transom, then 5 of its periods.
    for n in [&n1, &n3] {
        let w = n.resolved_wave().unwrap();
        assert_eq!((w.start, w.ramp), (2.0, 0.5));
        let hull = HullAtRest::of(n).unwrap();
        let want = end_after(n, hull.x_transom, 5.0);
        assert!(
            n.time.end >= want - 1e-9 && n.time.end < want + 0.011,
            "{}: end {} for {want}",
            n.name,
            n.time.end
        );
    }
    // Too little calm water, or too few periods, is refused with the reason.
    let (ok, err) = gencase(&strs(&args("0.05")));
    assert!(!ok && err.contains("--wave-start 0.05"), "{err}");
    let mut few = args("2.0");
    few[12] = "1".into();
    let (ok, err) = gencase(&strs(&few));
    assert!(!ok && err.contains("--periods 1"), "{err}");
}

#[test]
fn the_flume_without_its_hull_gauges_the_cg_and_runs_for_its_periods() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("near");
    let c3 = root().join("cases/case3.toml");
    let (ok, err) = gencase(&[
        "near-field",
        s(&c3),
        "-o",
        s(&out),
        "--dp",
        "0.03",
        "--no-hull",
    ]);
    assert!(ok, "{err}");
    let n = Case::load(&out.join("case3_nohull.toml")).unwrap();
    assert!(n.body.is_empty());
    let with_hull = {
        let (ok, err) = gencase(&["near-field", s(&c3), "-o", s(&out), "--dp", "0.03"]);
        assert!(ok, "{err}");
        Case::load(&out.join("case3.toml")).unwrap()
    };
    let hull = HullAtRest::of(&with_hull).unwrap();
    let g = |name: &str| n.gauge.iter().find(|g| g.name == name).unwrap();
    assert!((g("cg").x - hull.x_cg).abs() < 1e-4 && g("cg").y == 0.0);
    let v = g("cg_current");
    assert_eq!(v.kind, flume_schema::case::GaugeKind::Velocity);
    assert!((v.z.unwrap() + hull.draft).abs() < 1e-12);
    // The wave's front past the transom gauge, then ten encounter periods.
    assert!(
        (n.time.end - end_after(&n, g("transom").x, 10.0)).abs() < 0.011,
        "{}",
        n.time.end
    );
    // A wave that starts late (a calm-water start) and ramps in: the end moves with it.
    let late = dir.path().join("late");
    let (ok, err) = gencase(&[
        "near-field",
        s(&c3),
        "-o",
        s(&late),
        "--dp",
        "0.03",
        "--no-hull",
        "--wave-start",
        "3.0",
        "--ramp",
        "1.0",
    ]);
    assert!(ok, "{err}");
    let m = Case::load(&late.join("case3_nohull.toml")).unwrap();
    let w = m.resolved_wave().unwrap();
    assert_eq!((w.start, w.ramp), (3.0, 1.0));
    assert!(
        (m.time.end - n.time.end - 4.0).abs() < 0.011,
        "{}",
        m.time.end
    );
}

#[test]
fn the_2d_twin_is_the_hull_less_flume_s_section_at_the_same_kernel_width() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("near");
    let c1 = root().join("cases/case1.toml");
    let run = |flag: &str| {
        let (ok, err) = gencase(&["near-field", s(&c1), "-o", s(&out), "--dp", "0.04", flag]);
        assert!(ok, "{err}");
    };
    run("--no-hull");
    run("--twin-2d");
    let n = Case::load(&out.join("case1_nohull.toml")).unwrap();
    let t = Case::load(&out.join("case1_twin2d.toml")).unwrap();
    assert_eq!((t.dimension, t.domain.y), (2, None));
    assert!(!t.symmetry_y0 && !t.mirror_y_max && !t.periodic_y && t.body.is_empty());
    // The same section: length, depth, buffers, zones across x and under it, and wave.
    assert_eq!((t.domain.x, t.domain.z), (n.domain.x, n.domain.z));
    // (Debug: these sections derive no PartialEq.)
    let same = |a: &dyn std::fmt::Debug, b: &dyn std::fmt::Debug| {
        assert_eq!(format!("{a:?}"), format!("{b:?}"))
    };
    same(&t.inlet, &n.inlet);
    same(&t.outlet, &n.outlet);
    same(&t.relaxation, &n.relaxation);
    same(&t.wave, &n.wave);
    // h = coefh sqrt(D) dp: the 3D kernel's width, to the 1e-4 coefh is written with.
    assert!((t.h() / n.h() - 1.0).abs() < 1e-4, "{} {}", t.h(), n.h());
    // The check's four gauges where the 3D check has them, then one every 0.1 L_WL.
    for g in &n.gauge {
        let m = t.gauge.iter().find(|m| m.name == g.name).unwrap();
        assert_eq!((m.x, m.kind, m.z), (g.x, g.kind, g.z));
    }
    let along: Vec<f64> = t
        .gauge
        .iter()
        .filter(|g| g.name.starts_with("along"))
        .map(|g| g.x)
        .collect();
    let l = HullAtRest::of(&Case::load(&c1).unwrap()).unwrap().l_wl;
    let buffer = n.inlet.as_ref().unwrap().length;
    assert!((along[0] - buffer).abs() < 1e-4);
    assert!(
        along
            .windows(2)
            .all(|w| (w[1] - w[0] - 0.1 * l).abs() < 2e-4)
    );
    let last = *along.last().unwrap();
    assert!(last <= n.relaxation[1].from);
    // The twin runs on until the front has passed its farthest gauge at full height, then the
    // same 10 periods (the 3D check's end counts from the transom, its last gauge).
    let want = end_after(&t, last, 10.0);
    assert!(
        t.time.end >= want - 1e-9 && t.time.end < want + 0.011,
        "end {} for {want}",
        t.time.end
    );
    assert!(t.time.end > n.time.end);
    // It is a case sph runs: gencase particleises it in 2D.
    let (ok, err) = gencase(&[
        s(&out.join("case1_twin2d.toml")),
        "-o",
        s(&dir.path().join("run")),
    ]);
    assert!(ok, "{err}");
    // --below sets the depth in 1/kappa of the longest wave (the preview's 1.0).
    let shallow = dir.path().join("shallow");
    let (ok, err) = gencase(&[
        "near-field",
        s(&c1),
        "-o",
        s(&shallow),
        "--dp",
        "0.04",
        "--twin-2d",
        "--below",
        "1.0",
    ]);
    assert!(ok, "{err}");
    let kappa = t.resolved_wave().unwrap().kappa;
    let depth = -Case::load(&shallow.join("case1_twin2d.toml"))
        .unwrap()
        .domain
        .z[0];
    assert!(
        depth >= 1.0 / kappa - 1e-9 && depth < 1.0 / kappa + 0.04,
        "{depth}"
    );
    assert!((-t.domain.z[0] - 2.0 / kappa).abs() < 0.04);
}

#[test]
fn a_near_field_that_cannot_hold_its_hull_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().join("o");
    let text = source_text("case3");
    // Too shallow: the bottom zone's top within two supports of the keel.
    let shallow = dir.path().join("shallow.toml");
    std::fs::write(
        &shallow,
        format!("{text}\n[near_field]\nbelow = 0.3\nbottom_zone = 0.2\n"),
    )
    .unwrap();
    let (ok, err) = near_field(&[&shallow], &o, &["--dp", "0.03"]);
    assert!(!ok);
    assert!(
        err.contains("within two kernel supports") && err.contains("keel"),
        "{err}"
    );
    // The same depth given on the command line, over the source's [near_field].
    let c3 = root().join("cases/case3.toml");
    let (ok, err) = near_field(&[&c3], &o, &["--dp", "0.03", "--below", "0.3"]);
    assert!(!ok && err.contains("keel"), "{err}");
    // A zone weight out of the range a relaxation zone takes, named for its field.
    let flat = dir.path().join("flat.toml");
    std::fs::write(
        &flat,
        format!("{text}\n[near_field]\nwave_zone_psi = 0.0\n"),
    )
    .unwrap();
    let (ok, err) = near_field(&[&flat], &o, &[]);
    assert!(!ok && err.contains("near_field.wave_zone_psi"), "{err}");
    // Too narrow for its hull.
    let narrow = dir.path().join("narrow.toml");
    std::fs::write(&narrow, format!("{text}\n[near_field]\nbeside = 0.6\n")).unwrap();
    let (ok, err) = near_field(&[&narrow], &o, &["--dp", "0.03"]);
    assert!(!ok);
    assert!(err.contains("raise near_field.beside"), "{err}");
    // Two cases with different hulls share no flume.
    let other = dir.path().join("other.toml");
    std::fs::write(
        &other,
        text.replace(
            "position = [4.6956, 0.0, 0.12301]",
            "position = [4.6956, 0.0, 0.10301]",
        ),
    )
    .unwrap();
    let (ok, err) = near_field(&[&c3, &other], &o, &["--dp", "0.03"]);
    assert!(!ok);
    assert!(err.contains("hulls differ"), "{err}");
    // A resolution the wave cannot take is the schema's refusal, named for the written case
    // (case 3 sized with case 1, whose longer wave makes the flume deep enough for dp 0.04).
    let c1 = root().join("cases/case1.toml");
    let (ok, err) = near_field(&[&c1, &c3], &o, &["--dp", "0.04"]);
    assert!(!ok);
    assert!(err.contains("particles per wave height"), "{err}");
}

#[test]
fn a_fine_box_holds_the_hull_with_its_margin_on_the_coarse_lattice() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("near");
    let c1 = root().join("cases/case1.toml");
    let (dp, coefh) = (0.05, 1.0);
    // A near field of case 1 like the preview's (coefh 1.0 here, 1/kappa deep) with a fine box
    // at dp / 2.
    let preview = [
        "--dp", "0.05", "--coefh", "1.0", "--below", "1.0", "--refine",
    ];
    let flags = |ratio| [&preview[..], &[ratio]].concat();
    let (ok, err) = near_field(&[&c1], &out, &flags("2"));
    assert!(ok, "{err}");
    let n = Case::load(&out.join("case1.toml")).unwrap();
    let r = n.refine.clone().expect("a [refine] box");
    assert_eq!(r.ratio, 2);
    // Two levels step through the Symplectic's stages, whatever the source's integrator, which
    // gencase says it replaced.
    assert_eq!(n.time.integrator, Integrator::Symplectic);
    if Case::load(&c1).unwrap().time.integrator != Integrator::Symplectic {
        assert!(err.contains("run the Symplectic"), "{err}");
    }
    // The sides on the coarse lattice's cell faces: gencase will not move them.
    let (b, given) = (n.refine_box().unwrap(), n.refine_box_given().unwrap());
    for k in 0..3 {
        for side in 0..2 {
            assert!(
                (b[k][side] - given[k][side]).abs() < 1e-9,
                "{b:?} {given:?}"
            );
        }
    }
    let support = 2.0 * coefh * 3f64.sqrt() * dp;
    let hull = HullAtRest::of(&n).unwrap();
    // The default margin, 1.7 coarse supports of water around the hull at rest (the coarse
    // buffer, 4 dp = 0.2 m, and a fine support, 0.087 m, need 1.66), and less than one more dp
    // (each side moved outwards to the next face).
    let margins = [
        hull.x_bow - b[0][0],
        b[0][1] - hull.x_transom,
        -hull.draft - b[2][0],
    ];
    for m in margins {
        assert!(
            m >= 1.7 * support - 1e-9 && m < 1.7 * support + dp,
            "{margins:?}"
        );
    }
    // From the centre plane to the top (the elevation gauges through it read the fine level),
    // and to the side's mirror plane, which 1.7 supports beside the chine would leave under a
    // coarse support away: no interface there.
    assert_eq!(b[1][0], 0.0);
    assert_eq!(b[2][1], n.domain.z[1]);
    assert!((b[1][1] - n.domain.y.unwrap()[1]).abs() < 1e-9);
    assert_eq!(n.refine_interfaces()[1], [false, false]);
    // Particleised: the hull in the fine level only.
    let parts = dir.path().join("parts");
    let (ok, err) = gencase(&[s(&out.join("case1.toml")), "-o", s(&parts)]);
    assert!(ok, "{err}");
    assert!(!err.contains("moved"), "{err}");
    let summary = std::fs::read_to_string(parts.join("summary.csv")).unwrap();
    let row = |k: &str| -> f64 {
        summary
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{k},")))
            .unwrap_or_else(|| panic!("{k} in {summary}"))
            .parse()
            .unwrap()
    };
    assert_eq!(row("particles_body"), 0.0);
    assert!(row("fine_particles_body") > 1000.0);
    // Refused: a margin that lets the coarse buffer's far side onto the hull, a ratio the levels
    // do not take, a box that leaves no coarse water above the bottom's zone.
    let text = source_text("case1");
    for (extra, flag, want) in [
        ("refine_margin = 1.5", "2", "near_field.refine_margin"),
        ("", "5", "near_field.refine = 5"),
        ("refine_margin = 3.0", "2", "raise below"),
    ] {
        let src = dir.path().join("src.toml");
        std::fs::write(&src, format!("{text}\n[near_field]\n{extra}\n")).unwrap();
        let (ok, err) = near_field(&[&src], &dir.path().join("o"), &flags(flag));
        assert!(!ok && err.contains(want), "{extra} --refine {flag}: {err}");
    }
}
