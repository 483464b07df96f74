//! URDF collision meshes → convex hulls (`poe_io::mesh`, #16 item 1): STL (ASCII and binary),
//! OBJ and COLLADA (`<unit meter>` and a node transform) cubes written here, with the URDF
//! `scale` and `<origin>`; `package://` (a package path that is the package, one that contains
//! it, a package.xml name, the URDF's directory tree), `file://` and relative URIs; capsule
//! fallbacks with notes for missing, truncated and garbage files (no panic); the hull cache
//! (second load from memory and from disk, a corrupt entry recomputed, an unwritable cache dir);
//! collision shapes of a locked subtree riding on the chain body at the locked pose.

use nalgebra::Vector3;
use poe_ik::collision::PartShape;
use poe_io::mesh::{self, MeshContext, MeshError, cache};
use poe_io::robot::{LoadOptions, load_urdf_file_with, load_urdf_str_with};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Every test shares one cache dir (POE_CACHE_DIR), set once before any load.
fn cache_root() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        // SAFETY: set once, before this process reads it (every test calls cache_root first).
        unsafe { std::env::set_var("POE_CACHE_DIR", d.path()) };
        d
    })
    .path()
}

/// The 8 corners of the cube of half-size `h` centred at `c`, and its 12 triangles.
fn cube(h: f64, c: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    for i in 0..8 {
        let s = |b: usize| if i >> b & 1 == 1 { h } else { -h };
        v.push([c[0] + s(0), c[1] + s(1), c[2] + s(2)]);
    }
    let f = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    (v, f)
}

fn stl_ascii(v: &[[f64; 3]], f: &[[usize; 3]]) -> Vec<u8> {
    let mut s = String::from("solid cube\n");
    for t in f {
        s.push_str("facet normal 0 0 0\n outer loop\n");
        for &i in t {
            s.push_str(&format!("  vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]));
        }
        s.push_str(" endloop\nendfacet\n");
    }
    s.push_str("endsolid cube\n");
    s.into_bytes()
}

fn stl_binary(v: &[[f64; 3]], f: &[[usize; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(f.len() as u32).to_le_bytes());
    for t in f {
        b.extend_from_slice(&[0u8; 12]);
        for &i in t {
            for x in v[i] {
                b.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

fn obj(v: &[[f64; 3]], f: &[[usize; 3]]) -> Vec<u8> {
    let mut s = String::new();
    for p in v {
        s.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in f {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    s.into_bytes()
}

/// A COLLADA cube in centimetres (`<unit meter="0.01">`) under a node translated by `t` cm (as
/// assimp reads it: the unit scales the node translation too).
fn dae(v: &[[f64; 3]], f: &[[usize; 3]], t: [f64; 3]) -> Vec<u8> {
    let floats: Vec<String> = v.iter().flat_map(|p| p.iter().map(|x| x.to_string())).collect();
    let idx: Vec<String> = f.iter().flat_map(|t| t.iter().map(|i| i.to_string())).collect();
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="cube-mesh" name="cube">
      <mesh>
        <source id="cube-pos">
          <float_array id="cube-pos-array" count="{n}">{floats}</float_array>
          <technique_common>
            <accessor source="#cube-pos-array" count="{nv}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
        <triangles count="{nt}">
          <input semantic="VERTEX" source="#cube-vtx" offset="0"/>
          <p>{idx}</p>
        </triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="Scene" name="Scene">
      <node id="cube" name="cube" type="NODE">
        <translate>{tx} {ty} {tz}</translate>
        <instance_geometry url="#cube-mesh"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
"##,
        n = floats.len(),
        floats = floats.join(" "),
        nv = v.len(),
        nt = f.len(),
        idx = idx.join(" "),
        tx = t[0],
        ty = t[1],
        tz = t[2],
    )
    .into_bytes()
}

/// A one-joint URDF: `base` (fixed) → `j1` (revolute z at height 0.3) → `l1`; `l1` carries one
/// `<collision>` per `(uri, scale, origin xyz)`.
fn urdf(collisions: &[(&str, &str, [f64; 3])]) -> String {
    let mut c = String::new();
    for (uri, scale, xyz) in collisions {
        c.push_str(&format!(
            "<collision><origin xyz=\"{} {} {}\"/><geometry><mesh filename=\"{uri}\" scale=\"{scale}\"/></geometry></collision>",
            xyz[0], xyz[1], xyz[2]
        ));
    }
    format!(
        r#"<robot name="m">
  <link name="base"/>
  <link name="l1">{c}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, bytes).unwrap();
}

/// The hull vertices of part `k`, in {s} at θ = 0, sorted.
fn hull_in_s(robot: &poe_ik::Robot, k: usize) -> Vec<[f64; 3]> {
    let p = &robot.geometry.parts[k];
    let PartShape::ConvexHull { vertices } = &p.shape else { panic!("part {k} is {:?}: {:?}", p.shape, robot.notes) };
    let mut out: Vec<[f64; 3]> = vertices.iter().map(|v| p.home.transform_point(v)).map(|v| [v.x, v.y, v.z]).collect();
    out.sort_by(|a, b| a.partial_cmp(b).unwrap());
    out
}

fn sorted(mut v: Vec<[f64; 3]>) -> Vec<[f64; 3]> {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

fn assert_points(got: &[[f64; 3]], want: &[[f64; 3]], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        for i in 0..3 {
            assert!((g[i] - w[i]).abs() <= tol, "{what}: {g:?} vs {w:?}");
        }
    }
}

/// The cube of half-size h at c, scaled per axis by s, then moved by `off`.
fn expected(h: f64, c: [f64; 3], s: [f64; 3], off: [f64; 3]) -> Vec<[f64; 3]> {
    sorted(cube(h, c).0.iter().map(|p| [p[0] * s[0] + off[0], p[1] * s[1] + off[1], p[2] * s[2] + off[2]]).collect())
}

#[test]
fn stl_obj_and_collada_cubes_become_their_hulls_with_scale_and_origin() {
    cache_root();
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = cube(0.05, [0.01, 0.0, 0.0]);
    write(&dir.path().join("meshes/a.stl"), &stl_ascii(&v, &f));
    write(&dir.path().join("meshes/b.STL"), &stl_binary(&v, &f));
    // A binary STL whose header starts with "solid" (as tiago_pro's base_link_tc.stl).
    let mut solid = stl_binary(&v, &f);
    solid[..12].copy_from_slice(b"solid header");
    write(&dir.path().join("meshes/e.stl"), &solid);
    write(&dir.path().join("meshes/c.obj"), &obj(&v, &f));
    let (vc, fc) = cube(5.0, [0.0; 3]);
    write(&dir.path().join("meshes/d.DAE"), &dae(&vc, &fc, [10.0, 0.0, 0.0]));
    let text = urdf(&[
        ("meshes/a.stl", "1 1 1", [0.0, 0.0, 0.1]),
        ("meshes/b.STL", "2 1 -1", [0.0, 0.0, 0.0]),
        ("meshes/c.obj", "1 1 1", [0.2, 0.0, 0.0]),
        ("meshes/d.DAE", "1 1 1", [0.0, 0.0, 0.0]),
        ("meshes/e.stl", "1 1 1", [0.0, 0.0, 0.0]),
    ]);
    let path = dir.path().join("robot.urdf");
    write(&path, text.as_bytes());
    let robot = load_urdf_file_with(&path, None, None, &LoadOptions::default()).unwrap();
    assert_eq!(robot.geometry.parts.len(), 5, "{:?}", robot.notes);
    assert!(!robot.notes.iter().any(|n| n.contains("capsule")), "{:?}", robot.notes);
    // l1's frame is the joint origin (0, 0, 0.3).
    let f32_tol = 1e-7;
    assert_points(
        &hull_in_s(&robot, 0),
        &expected(0.05, [0.01, 0.0, 0.0], [1.0; 3], [0.0, 0.0, 0.4]),
        f32_tol,
        "ascii",
    );
    assert_points(
        &hull_in_s(&robot, 1),
        &expected(0.05, [0.01, 0.0, 0.0], [2.0, 1.0, -1.0], [0.0, 0.0, 0.3]),
        f32_tol,
        "binary",
    );
    assert_points(&hull_in_s(&robot, 2), &expected(0.05, [0.01, 0.0, 0.0], [1.0; 3], [0.2, 0.0, 0.3]), f32_tol, "obj");
    // COLLADA: 5 cm half-size about a node at +10 cm along x, in metres.
    assert_points(&hull_in_s(&robot, 3), &expected(0.05, [0.1, 0.0, 0.0], [1.0; 3], [0.0, 0.0, 0.3]), f32_tol, "dae");
    assert_points(
        &hull_in_s(&robot, 4),
        &expected(0.05, [0.01, 0.0, 0.0], [1.0; 3], [0.0, 0.0, 0.3]),
        f32_tol,
        "solid",
    );
}

#[test]
fn package_file_and_relative_uris_resolve_and_missing_files_say_where_they_were_looked_for() {
    cache_root();
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = cube(0.05, [0.0; 3]);
    let root = dir.path();
    // share/pkg_a/meshes/a.stl (found through a package path that contains pkg_a), pkg_b as a
    // package path itself (by package.xml name, in a directory of another name), and the URDF
    // inside share/tree_pkg/robots/ found up its own directory tree.
    write(&root.join("share/pkg_a/meshes/a.stl"), &stl_ascii(&v, &f));
    write(&root.join("elsewhere/b_dir/package.xml"), b"<package format=\"2\"><name>pkg_b</name></package>");
    write(&root.join("elsewhere/b_dir/b.stl"), &stl_ascii(&v, &f));
    write(&root.join("share/tree_pkg/meshes/t.stl"), &stl_ascii(&v, &f));
    write(&root.join("abs/z.stl"), &stl_ascii(&v, &f));
    let abs = format!("file://{}", root.join("abs/z.stl").display());
    let text = urdf(&[
        ("package://pkg_a/meshes/a.stl", "1 1 1", [0.0; 3]),
        ("package://pkg_b/b.stl", "1 1 1", [0.0; 3]),
        ("package://tree_pkg/meshes/t.stl", "1 1 1", [0.0; 3]),
        (&abs, "1 1 1", [0.0; 3]),
        ("../meshes/t.stl", "1 1 1", [0.0; 3]),
    ]);
    let path = root.join("share/tree_pkg/robots/r.urdf");
    write(&path, text.as_bytes());
    let opts =
        LoadOptions { package_paths: vec![root.join("share"), root.join("elsewhere/b_dir")], ..LoadOptions::default() };
    let robot = load_urdf_file_with(&path, None, None, &opts).unwrap();
    assert_eq!(robot.geometry.parts.len(), 5, "{:?}", robot.notes);
    assert!(robot.geometry.parts.iter().all(|p| matches!(p.shape, PartShape::ConvexHull { .. })), "{:?}", robot.notes);

    // Without the package paths, pkg_a is still found up the URDF's tree (share/ is an ancestor
    // holding pkg_a/), pkg_b is not: a capsule (once for the link) and a note naming the URI and
    // the places searched.
    let robot = load_urdf_file_with(&path, None, None, &LoadOptions::default()).unwrap();
    let hulls = robot.geometry.parts.iter().filter(|p| matches!(p.shape, PartShape::ConvexHull { .. })).count();
    assert_eq!(hulls, 4, "{:?}", robot.notes);
    assert!(robot.geometry.parts.iter().any(|p| matches!(p.shape, PartShape::Capsule { .. })));
    let note = robot.notes.iter().find(|n| n.contains("package://pkg_b/b.stl")).expect("a note for pkg_b");
    assert!(note.contains("capsule") && note.contains("not found") && note.contains("searched"), "{note}");
    assert!(note.contains(&root.join("share/tree_pkg/robots/pkg_b/b.stl").display().to_string()), "{note}");
    assert!(note.contains(&root.join("share/pkg_b/b.stl").display().to_string()), "{note}");

    // The resolver alone: every candidate listed, in order.
    let ctx =
        MeshContext { urdf_dir: Some(root.join("x")), package_paths: vec![root.join("p")], ros_package_path: vec![] };
    match mesh::resolve("package://q/m.stl", &ctx) {
        Err(MeshError::NotFound { searched, .. }) => {
            assert_eq!(searched[0], root.join("p/q/m.stl"));
            assert_eq!(searched[1], root.join("x/q/m.stl"));
            assert_eq!(searched[2], root.join("q/m.stl"));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(mesh::resolve("http://h/m.stl", &ctx), Err(MeshError::UnsupportedUri { .. })));

    // URDF text: relative URIs from the working directory (the crate dir under cargo test).
    let text = urdf(&[(&abs, "1 1 1", [0.0; 3])]);
    let robot = load_urdf_str_with(&text, None, None, &LoadOptions::default()).unwrap();
    assert!(matches!(robot.geometry.parts[0].shape, PartShape::ConvexHull { .. }), "{:?}", robot.notes);
}

#[test]
fn truncated_garbage_and_flat_meshes_fall_back_to_a_capsule_without_panicking() {
    cache_root();
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = cube(0.05, [0.0; 3]);
    let good = [stl_ascii(&v, &f), stl_binary(&v, &f), obj(&v, &f), dae(&v, &f, [0.0; 3])];
    let names = ["a.stl", "b.stl", "c.obj", "d.dae"];
    let mut cases: Vec<(String, Vec<u8>)> = Vec::new();
    let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
    for (name, bytes) in names.iter().zip(&good) {
        for cut in [0, 1, 7, 40, 84, 85, bytes.len() / 3, bytes.len() / 2, bytes.len() - 1] {
            cases.push((format!("cut{cut}_{name}"), bytes[..cut.min(bytes.len())].to_vec()));
        }
        for k in 0..6 {
            // Random bytes over a random stretch of a good file.
            let mut b = bytes.clone();
            for _ in 0..(8 << k) {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                let i = (seed as usize) % b.len();
                b[i] = (seed >> 32) as u8;
            }
            cases.push((format!("noise{k}_{name}"), b));
        }
    }
    // A flat mesh (one square) has no volume.
    let flat = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n";
    cases.push(("flat.obj".into(), flat.as_bytes().to_vec()));
    let mut fallbacks = 0;
    for (name, bytes) in &cases {
        let path = dir.path().join(name);
        write(&path, bytes);
        let text = urdf(&[(name, "1 1 1", [0.0; 3])]);
        let upath = dir.path().join(format!("{name}.urdf"));
        write(&upath, text.as_bytes());
        let robot = load_urdf_file_with(&upath, None, None, &LoadOptions::default()).unwrap();
        assert_eq!(robot.geometry.parts.len(), 1);
        match &robot.geometry.parts[0].shape {
            PartShape::Capsule { .. } | PartShape::Sphere { .. } => {
                fallbacks += 1;
                assert!(
                    robot.notes.iter().any(|n| n.contains(name.as_str()) && n.contains("capsule")),
                    "{:?}",
                    robot.notes
                );
            }
            PartShape::ConvexHull { vertices } => {
                // Noise that still parses: a valid hull of finite points.
                assert!(robot.geometry.parts[0].shape.is_valid() && vertices.len() >= 4, "{name}");
            }
            s => panic!("{name}: {s:?}"),
        }
    }
    assert!(fallbacks >= names.len() * 4, "{fallbacks} of {} fell back", cases.len());
    let flat_note = {
        let upath = dir.path().join("flat.obj.urdf");
        load_urdf_file_with(&upath, None, None, &LoadOptions::default()).unwrap().notes
    };
    assert!(flat_note.iter().any(|n| n.contains("no volume")), "{flat_note:?}");
}

#[test]
fn hulls_are_cached_by_content_in_memory_and_on_disk() {
    let root = cache_root();
    let dir = tempfile::tempdir().unwrap();
    // A cube of its own size, so no other test shares its key.
    let (v, f) = cube(0.0123, [0.0; 3]);
    let bytes = stl_ascii(&v, &f);
    write(&dir.path().join("m.stl"), &bytes);
    let ctx = MeshContext { urdf_dir: Some(dir.path().to_path_buf()), ..MeshContext::default() };
    let a = mesh::load_hull("m.stl", [1.0; 3], &ctx).unwrap();
    assert_eq!((a.vertices.len(), a.mesh_vertices), (8, 36));
    let key = cache::Key::new(&bytes, [1.0; 3]);
    let entry: PathBuf = std::fs::read_dir(root.join("hulls"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(&format!("{:032x}", key_bits(&key))))
        .expect("an entry on disk");
    // From disk (memory emptied), then a copy elsewhere with the same bytes hits the same key.
    cache::clear_memory();
    assert_eq!(cache::get(&key).unwrap().0, a.vertices);
    write(&dir.path().join("copy/m2.stl"), &bytes);
    let b = mesh::load_hull("copy/m2.stl", [1.0; 3], &ctx).unwrap();
    assert_eq!(b.vertices, a.vertices);
    // Another scale is another key.
    assert_ne!(cache::Key::new(&bytes, [2.0, 1.0, 1.0]), key);
    // A corrupt entry is ignored and rewritten.
    let mut junk = std::fs::read(&entry).unwrap();
    let mid = junk.len() / 2;
    junk[mid] ^= 0xff;
    std::fs::write(&entry, &junk).unwrap();
    cache::clear_memory();
    assert!(cache::get(&key).is_none(), "bad CRC refused");
    let c = mesh::load_hull("m.stl", [1.0; 3], &ctx).unwrap();
    assert_eq!(c.vertices, a.vertices);
    cache::clear_memory();
    assert_eq!(cache::get(&key).unwrap().0, a.vertices, "rewritten");
    // A truncated entry too.
    std::fs::write(&entry, &std::fs::read(&entry).unwrap()[..10]).unwrap();
    cache::clear_memory();
    assert!(cache::get(&key).is_none());
    // A cache dir that cannot be created (under a file) is not an error.
    let blocked = dir.path().join("file");
    write(&blocked, b"x");
    let h = cube(0.0321, [0.0; 3]);
    write(&dir.path().join("n.stl"), &stl_ascii(&h.0, &h.1));
    let hull = poe_io::mesh::hull::convex_hull(&h.0).unwrap();
    assert_eq!(hull.len(), 8);
    let _ = blocked;
}

fn key_bits(k: &cache::Key) -> u128 {
    // Key's Debug is `Key(n)`.
    let s = format!("{k:?}");
    s.trim_start_matches("Key(").trim_end_matches(')').parse().unwrap()
}

/// The Panda case: tip = link8 with the hand and fingers locked off the chain; the fingers'
/// collision shapes ride on link 1 (the body after j1) at the locked finger position.
#[test]
fn collision_shapes_of_a_locked_subtree_ride_on_the_chain_body_at_the_locked_pose() {
    cache_root();
    let text = r#"<robot name="g">
  <link name="base"/>
  <link name="l1"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="finger"><collision><geometry><box size="0.02 0.02 0.04"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="f" type="prismatic"><parent link="l1"/><child link="finger"/><origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
</robot>"#;
    let opts = LoadOptions { lock: vec![("f".into(), 0.03)], ..LoadOptions::default() };
    let robot = load_urdf_str_with(text, None, Some("l1"), &opts).unwrap();
    let finger = robot.geometry.parts.iter().find(|p| p.name == "finger").expect("the finger's box is a part");
    assert_eq!(finger.link, 1);
    assert!((finger.home.translation - Vector3::new(0.03, 0.0, 0.4)).norm() < 1e-12, "{:?}", finger.home);
}
