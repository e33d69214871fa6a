//! gencase on meshes and scenes made by the tests: exact volumes and normals, open meshes,
//! ASCII against binary STL, domain lattices, hydrostatic density, the default hull.

use flume_schema::Case;
use flume_schema::mesh::Mesh;
use flume_schema::particles::{ParticleKind, ParticleSet};
use gencase::geom::{dot, normalized, sub};
use gencase::surface::Surface;
use std::f64::consts::PI;
use std::path::Path;

fn sphere_mesh(r: f64, nlat: usize, nlon: usize) -> Mesh {
    let mut vertices = vec![[0.0, 0.0, r], [0.0, 0.0, -r]];
    for i in 1..nlat {
        let th = PI * i as f64 / nlat as f64;
        for j in 0..nlon {
            let ph = 2.0 * PI * j as f64 / nlon as f64;
            vertices.push([
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ]);
        }
    }
    let v = |i: usize, j: usize| 2 + (i - 1) * nlon + j % nlon;
    let mut triangles = Vec::new();
    for j in 0..nlon {
        triangles.push([0, v(1, j), v(1, j + 1)]);
        triangles.push([1, v(nlat - 1, j + 1), v(nlat - 1, j)]);
        for i in 1..nlat - 1 {
            triangles.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
            triangles.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
        }
    }
    Mesh {
        vertices,
        triangles,
    }
}

fn cube_mesh(half: f64) -> Mesh {
    Mesh::cuboid([-half; 3], [half; 3])
}

fn write_ascii_stl(path: &Path, m: &Mesh) {
    std::fs::write(path, m.to_ascii_stl()).unwrap();
}

/// A 3D still-water box [-0.3, 0.3]^2 x [-0.3, 0.3] with one body at the origin.
fn body_case(dir: &Path, stl: &str, dp: f64, dim: u8) -> Case {
    let y = if dim == 3 { "y = [-0.3, 0.3]\n" } else { "" };
    let text = format!(
        "version = 1\nname = \"t\"\ndimension = {dim}\n[resolution]\ndp = {dp}\ncoefh = 1.2\n\
         [domain]\nx = [-0.3, 0.3]\n{y}z = [-0.3, 0.3]\n[time]\nend = 1.0\n\
         [walls]\nsides = [\"bottom\"]\n\
         [[body]]\nname = \"b\"\nstl = \"{stl}\"\nmass = 1.0\ncog = [0.0, 0.0, 0.0]\ninertia = [1.0, 1.0, 1.0]\n\
         dof = [\"heave\"]\nposition = [0.0, 0.0, 0.0]\n"
    );
    let p = dir.join("case.toml");
    std::fs::write(&p, text).unwrap();
    let c = Case::load(&p).unwrap_or_else(|e| panic!("{e}"));
    c.check_bodies().unwrap();
    c
}

fn particleise(case: &Case) -> gencase::scene::Scene {
    let s = gencase::load_body(case, 0, false, None, None).unwrap();
    gencase::scene::build(case, &[s]).unwrap()
}

/// A sphere modelled as its y >= 0 half and mirrored, as CAD exports a hull: the seam's
/// vertices are y = +0 in the half and -0 in its mirror.
fn mirrored_sphere(r: f64, nlat: usize, nlon: usize) -> Mesh {
    let mut m = sphere_mesh(r, nlat, nlon);
    // The meridians at longitude 0 and pi are the seam: exactly y = 0 (sin pi is not 0).
    for v in &mut m.vertices {
        if v[1].abs() < 1e-12 {
            v[1] = 0.0;
        }
    }
    let half: Vec<[usize; 3]> = m
        .triangles
        .iter()
        .filter(|t| t.iter().all(|&i| m.vertices[i][1] >= 0.0))
        .copied()
        .collect();
    let n = m.vertices.len();
    let mut vertices = m.vertices.clone();
    vertices.extend(m.vertices.iter().map(|v| [v[0], -v[1], v[2]]));
    let mut triangles = half.clone();
    triangles.extend(half.iter().map(|t| [t[0] + n, t[2] + n, t[1] + n]));
    Mesh {
        vertices,
        triangles,
    }
}

#[test]
fn a_mirrored_half_is_welded_by_value_and_particleised_as_its_whole_twin() {
    let dir = tempfile::tempdir().unwrap();
    let m = mirrored_sphere(0.1, 12, 16);
    let seam = m
        .vertices
        .iter()
        .filter(|v| v[1] == 0.0 && v[1].is_sign_negative())
        .count();
    assert!(seam > 10, "the mirror has -0 seam vertices: {seam}");
    // The twin: the same triangles, every vertex given once.
    let mut twin = m.clone();
    twin.weld(0.0);
    write_ascii_stl(&dir.path().join("twin.stl"), &twin);
    write_ascii_stl(&dir.path().join("ascii.stl"), &m);
    gencase::write_stl(&dir.path().join("binary.stl"), &m).unwrap();
    let reference = particleise(&body_case(dir.path(), "twin.stl", 0.01, 3)).particles;
    for file in ["ascii.stl", "binary.stl"] {
        let path = dir.path().join(file);
        let (_, merged) = Mesh::read_welded(&path, 0.0).unwrap();
        assert!(
            merged >= seam,
            "{file}: {merged} welded, {seam} seam vertices"
        );
        let s = gencase::load_surface(&path, false)
            .unwrap_or_else(|e| panic!("{file}: refused: {e:#}"));
        assert!(s.report.is_closed(), "{file}: {}", s.report.describe());
        let p = particleise(&body_case(dir.path(), file, 0.01, 3)).particles;
        assert!(
            p == reference,
            "{file}: not the particles of the welded twin"
        );
    }
}

#[test]
fn a_seam_a_hair_apart_is_welded_within_the_given_tolerance() {
    // The cube's top face moved up by 0.1 um at its own vertices only (a CAD seam that does
    // not quite meet): open by value, closed when welded within 1 um.
    let dir = tempfile::tempdir().unwrap();
    let cube = cube_mesh(0.1);
    let mut m = Mesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    for t in &cube.triangles {
        let top = t.iter().all(|&i| cube.vertices[i][2] > 0.0);
        let base = m.vertices.len();
        for &i in t {
            let v = cube.vertices[i];
            m.vertices
                .push(if top { [v[0], v[1], v[2] + 1e-7] } else { v });
        }
        m.triangles.push([base, base + 1, base + 2]);
    }
    gencase::write_stl(&dir.path().join("seam.stl"), &m).unwrap();
    let e = gencase::load_surface(&dir.path().join("seam.stl"), false).unwrap_err();
    assert!(format!("{e:#}").contains("not closed"), "{e:#}");
    let case = body_case(dir.path(), "seam.stl", 0.02, 3);
    let s = gencase::load_body(&case, 0, false, Some(1e-6), None).unwrap();
    assert!(s.report.is_closed(), "{}", s.report.describe());
    assert_eq!(s.vertices.len(), 8);
    // The case's own weld key does the same.
    let text = std::fs::read_to_string(dir.path().join("case.toml"))
        .unwrap()
        .replace(
            "position = [0.0, 0.0, 0.0]\n",
            "position = [0.0, 0.0, 0.0]\nweld = 1e-6\n",
        );
    std::fs::write(dir.path().join("case.toml"), text).unwrap();
    let case = Case::load(&dir.path().join("case.toml")).unwrap();
    assert!(
        gencase::load_body(&case, 0, false, None, None)
            .unwrap()
            .report
            .is_closed()
    );
}

#[test]
fn a_hull_in_millimetres_with_its_scale_gives_the_particles_of_the_hull_in_metres() {
    let dir = tempfile::tempdir().unwrap();
    write_ascii_stl(&dir.path().join("m.stl"), &cube_mesh(0.1));
    let mut mm = cube_mesh(0.1);
    for v in &mut mm.vertices {
        *v = v.map(|c| c * 1000.0);
    }
    write_ascii_stl(&dir.path().join("mm.stl"), &mm);
    let metres = particleise(&body_case(dir.path(), "m.stl", 0.02, 3)).particles;
    let text = std::fs::read_to_string(dir.path().join("case.toml"))
        .unwrap()
        .replace("stl = \"m.stl\"", "stl = \"mm.stl\"\nstl_scale = 0.001");
    std::fs::write(dir.path().join("case.toml"), &text).unwrap();
    let case = Case::load(&dir.path().join("case.toml")).unwrap();
    let scaled = particleise(&case).particles;
    // The same lattice points inside; the surface points agree to the f32 rounding of the two
    // files (0.1 m and 100 mm are not the same f32 once scaled).
    assert_eq!(scaled.position, metres.position);
    assert_eq!(scaled.kind, metres.kind);
    let far = (0..scaled.len())
        .flat_map(|i| (0..3).map(move |k| (i, k)))
        .map(|(i, k)| (scaled.surface[i][k] - metres.surface[i][k]).abs())
        .fold(0.0, f64::max);
    assert!(far < 1e-7, "surface points {far} m apart");
}

fn body_points(set: &ParticleSet) -> Vec<usize> {
    (0..set.len())
        .filter(|&i| set.kind[i] == ParticleKind::Body)
        .collect()
}

#[test]
fn sphere_particle_volume_and_normals() {
    // Radius 0.1 m at dp = 0.01 m: 20 particles per diameter.
    let dir = tempfile::tempdir().unwrap();
    let r = 0.1;
    write_ascii_stl(&dir.path().join("s.stl"), &sphere_mesh(r, 64, 128));
    let case = body_case(dir.path(), "s.stl", 0.01, 3);
    let scene = particleise(&case);
    let exact = 4.0 / 3.0 * PI * r * r * r;
    let b = &scene.bodies[0];
    let e = (b.particle_volume - exact).abs() / exact;
    // Lattice points in a ball of 10 spacings: the counting error is O(R^-1.5), about 1 %.
    assert!(
        e < 0.02,
        "particle volume {} vs {exact}: {:.2} %",
        b.particle_volume,
        100.0 * e
    );
    // The inscribed faceted mesh loses about (2 pi / 128)^2 / 6 per direction: under 0.2 %.
    assert!((b.mesh_volume - exact).abs() / exact < 2e-3);
    let set = &scene.particles;
    let idx = body_points(set);
    assert!(idx.len() > 1000);
    let mut worst = 0.0f64;
    for &i in &idx {
        let exact_n = normalized(set.position[i]);
        let cos = dot(exact_n, set.normal[i]).clamp(-1.0, 1.0);
        worst = worst.max(cos.acos().to_degrees());
        // Surface point on the sphere and outside the particle.
        assert!((gencase::geom::norm(set.surface[i]) - r).abs() < 2e-4);
    }
    assert!(worst < 10.0, "worst normal {worst:.2} degrees");
    // Fluid never inside the sphere, and never closer than the lattice spacing to a body
    // particle: both sit on one lattice.
    let near: Vec<usize> = (0..set.len())
        .filter(|&i| {
            set.kind[i] == ParticleKind::Fluid && gencase::geom::norm(set.position[i]) < r + 0.03
        })
        .collect();
    assert!(near.len() > 1000);
    let mut closest = f64::INFINITY;
    for &i in &near {
        assert!(gencase::geom::norm(set.position[i]) > r - 1e-3);
        for &j in &idx {
            closest = closest.min(gencase::geom::norm(sub(set.position[i], set.position[j])));
        }
    }
    assert!(
        (closest - 0.01).abs() < 1e-9,
        "closest fluid-body pair {closest} m, dp 0.01 m"
    );
}

#[test]
fn cube_particle_volume_and_normals() {
    // Side 0.2 m at dp = 0.01 m, faces on lattice mid-planes: the count is exact.
    let dir = tempfile::tempdir().unwrap();
    write_ascii_stl(&dir.path().join("c.stl"), &cube_mesh(0.1));
    let case = body_case(dir.path(), "c.stl", 0.01, 3);
    let scene = particleise(&case);
    let b = &scene.bodies[0];
    // 20 lattice centres per side inside: 8000 cells of dp^3, exactly.
    assert_eq!(
        (b.particle_volume / 1e-6).round(),
        8000.0,
        "{}",
        b.particle_volume
    );
    assert!((b.particle_volume - 0.008).abs() < 1e-12);
    assert!((b.mesh_volume - 0.008).abs() < 1e-9);
    let dp = 0.01;
    let layers = scene.layers;
    let mut depths_seen = vec![0usize; layers];
    let set = &scene.particles;
    for i in body_points(set) {
        let p = set.position[i];
        // Exact normal: that of the nearest face.
        let k = (0..3)
            .max_by(|&a, &c| p[a].abs().total_cmp(&p[c].abs()))
            .unwrap();
        let mut n = [0.0; 3];
        n[k] = p[k].signum();
        let ang = dot(n, set.normal[i]).clamp(-1.0, 1.0).acos().to_degrees();
        // Equidistant from two faces (on a diagonal), either face is exact.
        let tie = (0..3)
            .filter(|&c| (p[c].abs() - p[k].abs()).abs() < 1e-12)
            .count()
            > 1;
        assert!(tie || ang < 10.0, "normal {:?} at {p:?}", set.normal[i]);
        // Layer j lies (j + 1/2) dp inside the surface, j < boundary_layers: the shell is
        // as thick as the kernel support needs, no thicker.
        let depth = 0.1 - p[k].abs();
        let j = depth / dp - 0.5;
        assert!(
            (j - j.round()).abs() < 1e-9 && j.round() >= 0.0 && (j.round() as usize) < layers,
            "body particle at {p:?}: depth {depth} m"
        );
        depths_seen[j.round() as usize] += 1;
    }
    assert!(
        depths_seen.iter().all(|&c| c > 0),
        "every one of the {layers} layers is there: {depths_seen:?}"
    );
    assert_eq!(
        body_points(set).len(),
        8000 - (20 - 2 * layers).pow(3),
        "the shell: the cube less its core"
    );
    let outer = body_points(set)
        .iter()
        .filter(|&&i| {
            let p = set.position[i];
            (0.1 - p.iter().fold(0.0f64, |m, v| m.max(v.abs())) - 0.005).abs() < 1e-9
        })
        .count();
    assert!(outer > 0, "outermost layer at dp/2 inside the faces");
}

#[test]
fn ascii_and_binary_stl_give_the_same_particles() {
    let dir = tempfile::tempdir().unwrap();
    let m = sphere_mesh(0.08, 24, 48);
    write_ascii_stl(&dir.path().join("a.stl"), &m);
    gencase::write_stl(&dir.path().join("b.stl"), &m).unwrap();
    let a = particleise(&body_case(dir.path(), "a.stl", 0.01, 3)).particles;
    let b = particleise(&body_case(dir.path(), "b.stl", 0.01, 3)).particles;
    assert_eq!(a, b);
}

#[test]
fn open_mesh_is_refused_with_where_it_is_open() {
    let dir = tempfile::tempdir().unwrap();
    let mut m = cube_mesh(0.1);
    m.triangles.remove(3); // a hole in the +z face
    write_ascii_stl(&dir.path().join("open.stl"), &m);
    let e = gencase::load_surface(&dir.path().join("open.stl"), false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not closed") && e.contains("3 open edges") && e.contains("open at the edge"),
        "{e}"
    );
    assert!(
        e.contains("z [0.1000, 0.1000]"),
        "the open edges are all on the top face: {e}"
    );
    // Behind the flag it goes on (the winding number bridges the hole).
    assert!(gencase::load_surface(&dir.path().join("open.stl"), true).is_ok());
    // Asked for, the three open edges are written as VTK lines, named in the refusal.
    let case = body_case(dir.path(), "open.stl", 0.02, 3);
    let vtk = dir.path().join("defects_b.vtk");
    let e = gencase::load_body(&case, 0, false, None, Some(&vtk)).unwrap_err();
    assert!(format!("{e:#}").contains("defects_b.vtk"), "{e:#}");
    let text = std::fs::read_to_string(&vtk).unwrap();
    assert!(text.contains("LINES 3 9"), "{text}");
    assert_eq!(
        text.lines().filter(|l| l.trim() == "1").count(),
        3,
        "{text}"
    );
}

#[test]
fn flipped_and_degenerate_triangles_are_counted_and_repaired() {
    let mut m = cube_mesh(0.1);
    m.triangles[4].swap(1, 2);
    m.triangles.push([0, 0, 1]);
    let s = Surface::new(&m);
    assert_eq!((s.report.flipped, s.report.degenerate), (1, 1));
    assert!((s.volume() - 0.008).abs() < 1e-12, "repaired orientation");
    let mut inv = cube_mesh(0.1);
    for t in &mut inv.triangles {
        t.swap(1, 2);
    }
    let s = Surface::new(&inv);
    assert!(s.report.inverted && s.volume() > 0.0);
}

#[test]
fn two_d_body_is_its_centre_plane_section() {
    let dir = tempfile::tempdir().unwrap();
    write_ascii_stl(&dir.path().join("s.stl"), &sphere_mesh(0.1, 64, 128));
    let case = body_case(dir.path(), "s.stl", 0.01, 2);
    let scene = particleise(&case);
    let b = &scene.bodies[0];
    let exact = PI * 0.01;
    assert!(
        (b.particle_volume - exact).abs() / exact < 0.02,
        "{} vs {exact}",
        b.particle_volume
    );
    let set = &scene.particles;
    for i in body_points(set) {
        assert_eq!(set.position[i][1], 0.0);
        let n = normalized(set.position[i]);
        assert!(dot(n, set.normal[i]) > 10f64.to_radians().cos());
    }
}

fn tank(dim: u8, top: &str, extra: &str) -> Case {
    let y = if dim == 3 { "y = [0.0, 0.2]\n" } else { "" };
    let text = format!(
        "version = 1\nname = \"tank\"\ndimension = {dim}\n{top}[resolution]\ndp = 0.02\ncoefh = 1.0\n\
         [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 1.0]\n{y}z = [-0.4, 0.2]\n[time]\nend = 1.0\n{extra}"
    );
    Case::from_str_at(&text, Path::new("tank.toml")).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn hydrostatic_tank_lattice_walls_and_density() {
    let case = tank(
        2,
        "",
        "[walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n",
    );
    let scene = gencase::scene::build(&case, &[]).unwrap();
    let set = &scene.particles;
    // 50 x 20 fluid particles exactly; 2h = 2 sqrt(2) dp: 3 layers.
    assert_eq!(set.count(ParticleKind::Fluid), 50 * 20);
    assert_eq!(scene.layers, 3);
    // Walls: bottom 3 x (50 + 2 x 3) and two ends 3 x 30 (domain height 0.6 m).
    assert_eq!(set.count(ParticleKind::Wall), 3 * 56 + 2 * 3 * 30);
    let b = 1000.0 * 20.0 * 20.0 / 7.0;
    for i in 0..set.len() {
        let p = set.position[i];
        if set.kind[i] == ParticleKind::Fluid {
            // Tait inverted for p = rho0 g depth.
            let want = 1000.0 * (1.0 + 1000.0 * 9.81 * (-p[2]) / b).powf(1.0 / 7.0);
            assert!((set.density[i] - want).abs() < 1e-9);
            assert!(p[2] < 0.0 && p[2] > -0.4);
        } else {
            // Wall normals point into the domain, from the particle to its nearest wall point.
            let n = set.normal[i];
            assert!((gencase::geom::norm(n) - 1.0).abs() < 1e-12);
            let s = set.surface[i];
            assert!(dot(n, sub(s, p)) > 0.0);
            assert!(s[0] >= 0.0 && s[0] <= 1.0 && s[2] >= -0.4);
        }
    }
}

#[test]
fn open_boundaries_tag_buffers_and_symmetry_makes_half() {
    let case = tank(
        3,
        "symmetry_y0 = true\n",
        "[current]\nu0 = 1.0\n[inlet]\nlength = 0.1\n[outlet]\nlength = 0.12\n[walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\n",
    );
    let scene = gencase::scene::build(&case, &[]).unwrap();
    let set = &scene.particles;
    assert_eq!(set.count(ParticleKind::InletBuffer), 5 * 10 * 20);
    assert_eq!(set.count(ParticleKind::OutletBuffer), 6 * 10 * 20);
    assert!(
        set.position.iter().all(|p| p[1] > 0.0),
        "only the y >= 0 half"
    );
    for i in 0..set.len() {
        if !set.kind[i].is_boundary() {
            assert_eq!(
                set.velocity[i],
                [1.0, 0.0, 0.0],
                "fluid starts with the current"
            );
        }
    }
}

#[test]
fn default_hull_regenerates_and_floats_in_balance() {
    let t = gencase::hull::Targets::table1();
    let fitted = gencase::hull::fit(&t, 1000.0).unwrap();
    // The shipped STL is what the code makes (f32 in the file).
    let shipped = Mesh::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/hull/c2s_parametric.stl"),
    )
    .unwrap();
    let s = Surface::new(&shipped);
    assert!(
        s.report.is_closed() && s.report.flipped == 0 && s.report.degenerate == 0,
        "{}",
        s.report.describe()
    );
    assert_eq!(shipped.triangles.len(), fitted.mesh.triangles.len());
    let fresh = Surface::new(&fitted.mesh);
    for i in 0..s.triangles.len() {
        let (a, _, _) = s.tri(i);
        let (b, _, _) = fresh.tri(i);
        assert!(
            gencase::geom::norm(sub(a, b)) < 1e-6,
            "triangle {i} differs: regenerate with `gencase hull`"
        );
    }
    // Archimedes from the shipped mesh at the reported floating position.
    let f = gencase::hydrostatics::float(&s, t.cog(), t.mass, 1000.0).unwrap();
    let placed = s.placed(t.cog(), [0.0, 0.0, f.cg_z], [0.0, f.pitch, 0.0]);
    let (v, c) = gencase::hydrostatics::submerged(&placed);
    assert!(
        (v * 1000.0 - 20.91).abs() / 20.91 < 0.01,
        "displacement {} kg",
        v * 1000.0
    );
    assert!(c[0].abs() < 1e-6, "buoyancy under the CG");
    // Table 1 dimensions: L_OA and B by construction, L_WL and B_WL fitted (f32 rounding).
    assert!(
        (f.lwl - t.lwl).abs() / t.lwl < 0.01 && (f.bwl - t.bwl).abs() / t.bwl < 0.01,
        "{f:?}"
    );
    let (lo, hi) = s.bounds();
    assert!(((hi[0] - lo[0]) - t.loa).abs() < 1e-6 && ((hi[1] - lo[1]) - t.beam).abs() < 1e-6);
    // The shipped cases place the hull as it floats.
    let case =
        Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/case3.toml")).unwrap();
    assert!(
        (case.body[0].position[2] - f.cg_z).abs() < 1e-4
            && (case.body[0].rotation[1] - f.pitch).abs() < 1e-5
    );
}

#[test]
fn extents_that_are_not_whole_dp_make_no_wall_on_an_open_side() {
    // 1.01 m and 0.61 m at dp = 0.02 m: 50.5 and 30.5 spacings. Walls at the bottom and at
    // x_min only: the x_max side is open (an outlet) and must stay open.
    let text = "version = 1\nname = \"t\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 1.01]\nz = [-0.4, 0.21]\n[time]\nend = 1.0\n\
                [walls]\nsides = [\"bottom\", \"x_min\"]\n";
    let case = Case::from_str_at(text, Path::new("t.toml")).unwrap();
    let scene = gencase::scene::build(&case, &[]).unwrap();
    let set = &scene.particles;
    set.check().unwrap();
    assert_eq!(scene.cells.cells[0], 50);
    let snapped: Vec<&str> = scene.cells.snapped().iter().map(|s| s.0).collect();
    assert_eq!(snapped, ["x", "z"]);
    assert_eq!(set.count(ParticleKind::Fluid), 50 * 20);
    for i in 0..set.len() {
        let p = set.position[i];
        if set.kind[i] == ParticleKind::Wall {
            // Only in the layers beyond x = 0 or below z = -0.4.
            assert!(p[0] < 0.0 || p[2] < -0.4, "wall particle at {p:?}");
            assert!(p[0] < 1.0, "a wall across the open outlet at {p:?}");
            let n = set.normal[i];
            assert!(
                (gencase::geom::norm(n) - 1.0).abs() < 1e-12,
                "{n:?} at {p:?}"
            );
        } else {
            assert!(p[0] > 0.0 && p[0] < 1.0, "fluid at {p:?}");
        }
    }
    // 3 layers under 50 + 3 columns, 3 layers beside 30 rows of the domain's height.
    assert_eq!(set.count(ParticleKind::Wall), 3 * 53 + 3 * 30);
}

#[test]
fn blocks_meeting_on_a_lattice_centre_make_it_once() {
    // x = 0.11 is a lattice centre at dp = 0.02 (0.01 + 5 dp): both blocks claim it.
    let text = "version = 1\nname = \"t\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 0.4]\nz = [0.0, 0.2]\nstill_water = false\n\
                [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.11, 0.1]\n\
                [[fluid_block]]\nmin = [0.11, 0.0]\nmax = [0.31, 0.1]\n[time]\nend = 1.0\n";
    let case = Case::from_str_at(text, Path::new("t.toml")).unwrap();
    let set = gencase::scene::build(&case, &[]).unwrap().particles;
    set.check().unwrap();
    // Columns at x = 0.01 .. 0.31 (16), rows at z = 0.01 .. 0.09 (5).
    assert_eq!(set.count(ParticleKind::Fluid), 16 * 5);
}

#[test]
fn walls_beside_a_column_start_hydrostatic() {
    let text = "version = 1\nname = \"db\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
                [fluid]\nc0 = 30.0\n[domain]\nx = [0.0, 0.5]\nz = [0.0, 0.3]\nstill_water = false\n\
                [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.1, 0.2]\n[time]\nend = 1.0\n\
                [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n";
    let case = Case::from_str_at(text, Path::new("db.toml")).unwrap();
    let set = gencase::scene::build(&case, &[]).unwrap().particles;
    let mut checked = 0;
    for i in 0..set.len() {
        let p = set.position[i];
        if set.kind[i] != ParticleKind::Wall {
            continue;
        }
        // The x_min wall beside the column, and the floor under it: the column's hydrostatic
        // density at the particle's depth. The far wall (x_max, no water there) at rho0.
        let beside = p[0] < 0.0 && p[2] < 0.2;
        let under = p[2] < 0.0 && p[0] < 0.1;
        let want = if beside || under {
            gencase::scene::hydrostatic_density(&case, p[2], 0.2)
        } else {
            1000.0
        };
        assert!(
            (set.density[i] - want).abs() < 1e-9,
            "wall at {p:?}: {} against {want}",
            set.density[i]
        );
        if beside {
            checked += 1;
        }
    }
    // Three layers beside the column's 20 rows and the 3 rows of the corner under it.
    assert_eq!(checked, 3 * 23);
    // Under the foot of the column the excess is rho0 g H / c0^2 to first order (2.2 kg/m^3
    // here), not the 0 of a wall started at rho0.
    let foot = gencase::scene::hydrostatic_density(&case, -0.005, 0.2);
    let linear = 1000.0 * 9.81 * 0.205 / (30.0 * 30.0);
    assert!(((foot - 1000.0) - linear).abs() < 0.02 * linear, "{foot}");
}

#[test]
fn each_shell_faces_outwards_by_its_own_volume() {
    // Two cubes of side 0.2 m in one mesh, the second one turned inside out: judged on the
    // total (0.008 - 0.008 = 0) it would be lost; each shell is turned by its own volume.
    let a = cube_mesh(0.1);
    let mut b = Mesh::cuboid([0.3, -0.1, -0.1], [0.5, 0.1, 0.1]);
    for t in &mut b.triangles {
        t.swap(1, 2);
    }
    let offset = a.vertices.len();
    let mut m = a.clone();
    m.vertices.extend(b.vertices.iter().copied());
    m.triangles
        .extend(b.triangles.iter().map(|t| t.map(|v| v + offset)));
    let s = Surface::new(&m);
    assert_eq!((s.report.shells, s.report.inverted_shells), (2, 1));
    assert!((s.volume() - 0.016).abs() < 1e-12, "{}", s.volume());
    assert!(s.report.describe().contains("1 of 2 shells"));
}

#[test]
fn a_symmetric_body_is_cut_at_y_0_and_a_lopsided_one_refused() {
    let dir = tempfile::tempdir().unwrap();
    let case_text = |stl: &str| {
        format!(
            "version = 1\nname = \"t\"\ndimension = 3\nsymmetry_y0 = true\n[resolution]\ndp = 0.02\ncoefh = 1.0\n\
             [domain]\nx = [-0.4, 0.4]\ny = [0.0, 0.4]\nz = [-0.4, 0.4]\n[time]\nend = 1.0\n\
             [[body]]\nname = \"b\"\nstl = \"{stl}\"\nmass = 1.0\ncog = [0.0, 0.0, 0.0]\ninertia = [1.0, 1.0, 1.0]\n\
             dof = [\"heave\", \"pitch\"]\nposition = [0.0, 0.0, 0.0]\n"
        )
    };
    let load = |stl: &str| {
        let p = dir.path().join("case.toml");
        std::fs::write(&p, case_text(stl)).unwrap();
        Case::load(&p).unwrap_or_else(|e| panic!("{e}"))
    };
    // A box symmetric about y = 0: the summary's mesh volume is its y >= 0 half.
    write_ascii_stl(
        &dir.path().join("sym.stl"),
        &Mesh::cuboid([-0.2, -0.1, -0.1], [0.2, 0.1, 0.1]),
    );
    let case = load("sym.stl");
    let s = gencase::load_surface(&case.body_stl(0), false).unwrap();
    let scene = gencase::scene::build(&case, &[s]).unwrap();
    let b = &scene.bodies[0];
    // (The STL holds f32 vertices: 0.1 is 0.1 + 1.5e-9.)
    assert!(
        (b.mesh_volume - 0.008).abs() < 1e-6 * 0.008,
        "{}",
        b.mesh_volume
    );
    assert!((b.particle_volume - b.mesh_volume).abs() / b.mesh_volume < 0.05);
    // A box reaching further to +y than to -y is refused.
    write_ascii_stl(
        &dir.path().join("lop.stl"),
        &Mesh::cuboid([-0.2, -0.05, -0.1], [0.2, 0.15, 0.1]),
    );
    let case = load("lop.stl");
    let s = gencase::load_surface(&case.body_stl(0), false).unwrap();
    let e = gencase::scene::build(&case, &[s])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("75.00 %") && e.contains("symmetric"), "{e}");
    // A body placed off the plane, or rolled, is refused by the case check.
    for (from, to, field) in [
        (
            "position = [0.0, 0.0, 0.0]",
            "position = [0.0, 0.05, 0.0]",
            "position",
        ),
        (
            "position = [0.0, 0.0, 0.0]",
            "position = [0.0, 0.0, 0.0]\nrotation = [0.1, 0.0, 0.0]",
            "rotation",
        ),
    ] {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, case_text("sym.stl").replace(from, to)).unwrap();
        let e = Case::load(&p).unwrap_err();
        assert_eq!(
            e.field.as_deref(),
            Some(&*format!("body[0].{field}")),
            "{e}"
        );
    }
}

/// The lattice axis of points lo + (i + 1/2) dp covering [lo, hi].
fn axis(lo: f64, hi: f64, dp: f64) -> Vec<f64> {
    let n = ((hi - lo) / dp).ceil() as usize;
    (0..n).map(|i| lo + (i as f64 + 0.5) * dp).collect()
}

#[test]
fn the_row_inside_test_agrees_with_the_winding_number_point_by_point() {
    let hull = Mesh::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/hull/c2s_parametric.stl"),
    )
    .unwrap();
    // The hull, a sphere, and a cube whose faces and edges the rows run exactly through (at
    // dp 0.025 m, points at -0.1 + 0.0125 + k 0.025: through the edges at +-0.1? no, beside; at
    // an offset of half a dp they are): every point as the winding number says.
    let cases: Vec<(&str, Mesh, f64, f64)> = vec![
        ("hull", hull, 0.02, 0.0),
        ("sphere", sphere_mesh(0.1, 16, 32), 0.0071, 0.0),
        ("cube", cube_mesh(0.1), 0.025, -0.0125),
    ];
    for (name, mesh, dp, shift) in cases {
        let s = Surface::new(&mesh);
        let (lo, hi) = s.bounds();
        let [xs, ys, zs] =
            std::array::from_fn(|k| axis(lo[k] - dp + shift, hi[k] + dp + shift, dp));
        let (mask, fallback) = gencase::inside::Rows {
            xs: &xs,
            ys: &ys,
            zs: &zs,
            dp,
        }
        .inside(&s)
        .unwrap();
        let mut n = 0;
        let mut inside = 0;
        for &x in &xs {
            for &y in &ys {
                for &z in &zs {
                    let w = s.winding([x, y, z]) > 0.5;
                    assert_eq!(mask[n], w, "{name}: point ({x}, {y}, {z})");
                    inside += usize::from(w);
                    n += 1;
                }
            }
        }
        assert!(inside > 50, "{name}: {inside} points inside");
        eprintln!("{name}: {n} points, {inside} inside, {fallback} by the winding number");
        if name == "cube" {
            assert!(fallback > 0, "the cube's rows graze its faces");
        }
    }
}

/// The rows' inside test on a lattice of spacing dp over the mesh's box.
fn inside_points(m: &Mesh, dp: f64) -> Vec<bool> {
    let s = Surface::new(m);
    let (lo, hi) = s.bounds();
    let [xs, ys, zs] = std::array::from_fn(|k| axis(lo[k], hi[k], dp));
    gencase::inside::Rows {
        xs: &xs,
        ys: &ys,
        zs: &zs,
        dp,
    }
    .inside(&s)
    .unwrap()
    .0
}

#[test]
fn a_fine_and_a_coarse_mesh_of_one_sphere_give_its_volume_and_a_subdivided_hull_its_particles() {
    // A sphere of radius 0.1 m as 9 024 and as 25 times as many triangles, on a lattice of dp
    // 5 mm (40 points across): each one's particle volume within 0.5 % of 4/3 pi r^3 and of
    // the other's.
    let exact = 4.0 / 3.0 * PI * 0.1f64.powi(3);
    let dp = 0.005;
    let volumes: Vec<f64> = [(48, 96), (240, 480)]
        .iter()
        .map(|&(nlat, nlon)| {
            let inside = inside_points(&sphere_mesh(0.1, nlat, nlon), dp);
            inside.iter().filter(|&&v| v).count() as f64 * dp.powi(3)
        })
        .collect();
    for v in &volumes {
        eprintln!(
            "particle volume {v}, exact {exact}: {:+.3} %",
            100.0 * (v / exact - 1.0)
        );
        assert!((v / exact - 1.0).abs() < 0.005, "{v} against {exact}");
    }
    assert!((volumes[1] / volumes[0] - 1.0).abs() < 0.005, "{volumes:?}");
    // The default hull split 5 x 5 (25 times the triangles): the same lattice points inside.
    let hull = Mesh::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/hull/c2s_parametric.stl"),
    )
    .unwrap();
    let fine = hull.subdivided(5);
    assert_eq!(fine.triangles.len(), 25 * hull.triangles.len());
    let s = Surface::new(&fine);
    assert!(s.report.is_closed(), "{}", s.report.describe());
    assert!((s.volume() / Surface::new(&hull).volume() - 1.0).abs() < 1e-12);
    assert!(
        inside_points(&fine, 0.013) == inside_points(&hull, 0.013),
        "the same points inside"
    );
}

#[test]
fn two_bodies_get_their_own_particles_summary_rows_and_body_index() {
    // The stability suite's two boxes side by side (cases/stability/two_bodies.toml).
    let case = Case::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/stability/two_bodies.toml"),
    )
    .unwrap()
    .with_resolution(Some(0.01), None)
    .unwrap();
    let surfaces: Vec<Surface> = (0..2)
        .map(|i| gencase::load_body(&case, i, false, None, None).unwrap())
        .collect();
    let scene = gencase::scene::build(&case, &surfaces).unwrap();
    assert_eq!(scene.bodies.len(), 2);
    let set = &scene.particles;
    for (k, b) in scene.bodies.iter().enumerate() {
        let own = (0..set.len())
            .filter(|&i| set.kind[i] == ParticleKind::Body && set.body[i] == k as u16)
            .count();
        assert_eq!(own, b.particles, "{}", b.name);
        // 0.15 x 0.1 m at dp 0.01 m: 150 lattice points each.
        assert_eq!(b.particles, 150, "{}", b.name);
    }
    let rows = gencase::summary_rows(&case, &scene, 0.0);
    for name in ["body_left_particles", "body_right_particles"] {
        assert!(rows.iter().any(|(k, _)| k == name), "{name} missing");
    }
}

/// `body_case` with a heel and the body's lattice appended to its `[[body]]`.
fn heeled_case(dir: &Path, stl: &str, dp: f64, heel: f64, lattice: &str) -> Case {
    let c = body_case(dir, stl, dp, 3);
    let mut text = std::fs::read_to_string(&c.path).unwrap();
    text.push_str(&format!(
        "rotation = [{heel}, 0.0, 0.0]\nlattice = \"{lattice}\"\n"
    ));
    std::fs::write(&c.path, text).unwrap();
    Case::load(&c.path).unwrap_or_else(|e| panic!("{e}"))
}

/// Body particles turned back upright (the inverse of the case's rotation about its position,
/// here the origin), and how many of them lack a mirror image across y = 0 among the others.
fn upright_unmirrored(set: &ParticleSet, heel: f64) -> (Vec<[f64; 3]>, usize) {
    let back: Vec<[f64; 3]> = body_points(set)
        .into_iter()
        .map(|i| Mesh::place(set.position[i], [0.0; 3], [0.0; 3], [-heel, 0.0, 0.0]))
        .collect();
    let key = |p: [f64; 3]| p.map(|c| (c * 1e6).round() as i64);
    let all: std::collections::HashSet<[i64; 3]> = back.iter().map(|&p| key(p)).collect();
    let missing = back
        .iter()
        .filter(|&&p| !all.contains(&key([p[0], -p[1], p[2]])))
        .count();
    (back, missing)
}

#[test]
fn a_heeled_body_on_its_own_lattice_is_its_upright_particles_turned() {
    // A box 0.2 x 0.14 x 0.1 m heeled 13.63 degrees (the roll decay's), dp 0.02 m: on the
    // flume's lattice its particles are the lattice points inside the heeled box, which turned
    // back upright are not symmetric about the box's centre plane; on its own lattice they are
    // the upright box's particles turned, symmetric to rounding.
    let dir = tempfile::tempdir().unwrap();
    write_ascii_stl(
        &dir.path().join("b.stl"),
        &Mesh::cuboid([-0.1, -0.07, -0.05], [0.1, 0.07, 0.05]),
    );
    let (dp, heel) = (0.02, 13.63f64.to_radians());
    let flume = particleise(&heeled_case(dir.path(), "b.stl", dp, heel, "flume"));
    let (_, lopsided) = upright_unmirrored(&flume.particles, heel);
    assert!(
        lopsided > 20,
        "on the flume's lattice only {lopsided} particles lack their mirror image"
    );
    let own = particleise(&heeled_case(dir.path(), "b.stl", dp, heel, "body"));
    let (back, unmatched) = upright_unmirrored(&own.particles, heel);
    assert_eq!(unmatched, 0, "on its own lattice");
    let upright = particleise(&body_case(dir.path(), "b.stl", dp, 3));
    let mut a: Vec<[i64; 3]> = back
        .iter()
        .map(|p| p.map(|c| (c * 1e6).round() as i64))
        .collect();
    let mut b: Vec<[i64; 3]> = body_points(&upright.particles)
        .into_iter()
        .map(|i| upright.particles.position[i].map(|c| (c * 1e6).round() as i64))
        .collect();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b, "the upright body's particles, turned");
    // Surface points and normals turned with them: the surface point on the heeled box's
    // surface, the normal a unit vector from the particle towards it.
    let set = &own.particles;
    for i in body_points(set) {
        let s = Mesh::place(set.surface[i], [0.0; 3], [0.0; 3], [-heel, 0.0, 0.0]);
        // The mesh's vertices are f32 (STL).
        let on_face = (s[0].abs() - 0.1).abs() < 1e-6
            || (s[1].abs() - 0.07).abs() < 1e-6
            || (s[2].abs() - 0.05).abs() < 1e-6;
        assert!(on_face, "surface point {s:?} off the box");
        assert!((gencase::geom::norm(set.normal[i]) - 1.0).abs() < 1e-6);
        let toward = sub(set.surface[i], set.position[i]);
        if gencase::geom::norm(toward) > 1e-6 {
            assert!(dot(normalized(toward), set.normal[i]) > 0.999);
        }
    }
    // The fluid: none inside the heeled box, none nearer a body particle than the minimum gap,
    // and what the gap costs is a thin shell: within 1 % of the flume lattice's fluid.
    let fluid: Vec<usize> = (0..set.len())
        .filter(|&i| set.kind[i] == ParticleKind::Fluid)
        .collect();
    let body = body_points(set);
    let mut closest = f64::INFINITY;
    for &i in &fluid {
        let u = Mesh::place(set.position[i], [0.0; 3], [0.0; 3], [-heel, 0.0, 0.0]);
        assert!(
            !(u[0].abs() < 0.1 && u[1].abs() < 0.07 && u[2].abs() < 0.05),
            "fluid at {u:?} inside the box"
        );
        for &j in &body {
            closest = closest.min(gencase::geom::norm(sub(set.position[i], set.position[j])));
        }
    }
    assert!(
        closest >= gencase::scene::MIN_GAP * dp - 1e-12,
        "closest fluid-body pair {closest} m"
    );
    let n_flume = (0..flume.particles.len())
        .filter(|&i| flume.particles.kind[i] == ParticleKind::Fluid)
        .count();
    let lost = n_flume as f64 - fluid.len() as f64;
    assert!(
        lost.abs() < 0.01 * n_flume as f64,
        "fluid {} against {n_flume} on the flume's lattice",
        fluid.len()
    );
}
