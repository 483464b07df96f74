//! Hostile URDF texts (#14): each ends in an error (or a note) that says what is wrong and on
//! which line, fast and without overflowing the stack; valid controls load with unchanged FK.

use nalgebra::{Matrix4, Rotation3, Vector3};
use poe_core::robots;
use poe_io::urdf::{LoadedUrdf, load_file, load_str};

const ASSET: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/sawyer.urdf");

/// A minimal 2-link arm; the line numbers below are those of its file.
#[path = "../../../tests/support/urdf_arm.rs"]
mod urdf_arm;
use urdf_arm::{ARM, arm, arm_plus};

/// `depth` nested elements (each opened and closed), on one line.
fn nested(depth: usize) -> String {
    format!("<robot name=\"deep\">{}{}</robot>", "<a>".repeat(depth), "</a>".repeat(depth))
}

enum Expect {
    /// An error whose message has all these words.
    Error(&'static [&'static str]),
    /// Loads, with a note that has all these words.
    Note(&'static [&'static str]),
    /// Loads with the FK of `ARM`.
    SameArm,
}
use Expect::*;

fn cases() -> Vec<(&'static str, String, Expect)> {
    let cycle = r#"<robot name="c">
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="ab" type="revolute"><parent link="a"/><child link="b"/></joint>
  <joint name="bc" type="revolute"><parent link="b"/><child link="c"/></joint>
  <joint name="ca" type="revolute"><parent link="c"/><child link="a"/></joint>
</robot>"#;
    let laughs = format!(
        "<?xml version=\"1.0\"?>\n<!DOCTYPE lolz [<!ENTITY lol \"lol\">{}]>\n<robot name=\"&lol9;\"/>",
        (1..10).map(|i| format!("<!ENTITY lol{i} \"{}\">", format!("&lol{};", i - 1).repeat(10))).collect::<String>()
    );
    let long_value = "0 ".repeat(500_000);
    let long_name = "n".repeat(100_000);
    vec![
        // Empty and not XML.
        ("empty file", String::new(), Error(&["is empty"])),
        ("only whitespace", " \n\t\r\n  ".into(), Error(&["is empty"])),
        ("only a BOM", "\u{feff}\n".into(), Error(&["is empty"])),
        ("plain text", "hello, robot".into(), Error(&["is not XML"])),
        ("JSON", "{\"robot\": {\"name\": \"x\"}}".into(), Error(&["is not XML"])),
        ("control bytes", "\u{1}\u{2}<robot/>".into(), Error(&["is not", "line 1"])),
        // Truncated.
        ("truncated in a joint", ARM.lines().take(15).collect::<Vec<_>>().join("\n"), Error(&["ends before the <joint> element opened at line 13 is closed"])),
        ("truncated in a tag", "<robot name=\"x\">\n  <link name=".into(), Error(&["ends before the <link> element opened at line 2 is closed"])),
        ("truncated after the root", ARM.lines().take(3).collect::<Vec<_>>().join("\n"), Error(&["ends before the <robot> element opened at line 2 is closed"])),
        ("truncated in a comment", "<robot name=\"x\">\n<!-- a comment".into(), Error(&["ends before the <robot> element opened at line 1 is closed"])),
        // Wrong root, xacro.
        ("another root", "<foo/>".into(), Error(&["has no <robot> element (the root element is <foo> at line 1)"])),
        ("another root after a comment", "<?xml version=\"1.0\"?>\n<!-- sdf -->\n<sdf version=\"1.6\"><model/></sdf>".into(), Error(&["has no <robot> element (the root element is <sdf> at line 3)"])),
        ("empty xacro stub", "<robot name=\"ur3\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n  <xacro:include filename=\"$(find ur_description)/urdf/ur3.urdf.xacro\"/>\n</robot>".into(), Error(&["defines no links", "line 1", "xacro"])),
        ("empty robot", "<robot name=\"x\"/>".into(), Error(&["defines no links"])),
        ("xacro prefix not declared", arm_plus("<xacro:property name=\"pi\" value=\"3.14\"/>"), Error(&["namespace prefix 'xacro:'", "line 20, column 2", "expanded with xacro"])),
        // XML that is not well-formed.
        ("mismatched close tag", arm("<child link=\"l1\"/>", "<child link=\"l1\"></parent>"), Error(&["is not well-formed XML", "</parent>", "line 9"])),
        ("a tag broken by a newline (fuzzing)", arm("rpy=\"0 0 0\"/>", "rpy=\"0 0 0\"/\n>"), Error(&["is not well-formed XML", "'\\n' at line 7"])),
                ("unbound prefix (RustyXML panicked)", "<i xmlns=\" \":=\"\"/>".into(), Error(&["is not well-formed XML", "line 1"])),
        ("billion laughs", laughs, Error(&["<!DOCTYPE> declaration at line 2", "expands no XML entities"])),
        ("undefined entity", arm("name=\"arm\"", "name=\"&arm;\""), Error(&["unknown entity reference '&arm;'", "line 2"])),
        ("deep nesting (12 500)", nested(12_500), Error(&["elements nested deeper than 256 levels (line 1)"])),
        ("deep nesting, truncated", nested(12_500)[..40_000].to_string(), Error(&["elements nested deeper than 256 levels (line 1)"])),
        // Names defined twice, missing, two parents, cycles.
        ("duplicate link", arm_plus("  <link name=\"l1\"/>"), Error(&["link 'l1' is defined twice (lines 4 and 20)"])),
        ("duplicate joint", arm("name=\"j2\"", "name=\"j1\""), Error(&["joint 'j1' is defined twice (lines 6 and 13)"])),
        ("cycle a → b → c → a", cycle.into(), Error(&["the joints form a cycle: a → b → c → a"])),
        ("joint from a link to itself", arm("<child link=\"l2\"/>", "<child link=\"l1\"/>"), Error(&["cycle: l1 → l1"])),
        ("two parent joints", arm_plus("  <joint name=\"j3\" type=\"fixed\"><parent link=\"base\"/><child link=\"l2\"/></joint>"), Error(&["link 'l2' has two parent joints, 'j2' (line 13) and 'j3' (line 20)"])),
        ("unknown parent link", arm("<parent link=\"base\"/>", "<parent link=\"bse\"/>"), Error(&["joint 'j1': the parent link 'bse' (line 8) is not defined (did you mean 'base'?)"])),
        ("unknown child link", arm("<child link=\"l2\"/>", "<child link=\"link2\"/>"), Error(&["joint 'j2': the child link 'link2' (line 16) is not defined"])),
        ("joint without parent", arm("<parent link=\"base\"/>", ""), Error(&["joint 'j1' (line 6) has no <parent> element"])),
        ("joint without child", arm("<child link=\"l2\"/>", ""), Error(&["joint 'j2' (line 13) has no <child> element"])),
        ("parent without link attribute", arm("<parent link=\"base\"/>", "<parent/>"), Error(&["joint 'j1'", "<parent> at line 8 has no link attribute"])),
        ("link without name", arm("<link name=\"base\"/>", "<link/>"), Error(&["the <link> element at line 3 has no name attribute"])),
        ("joint without name", arm("<joint name=\"j2\" type=\"revolute\">", "<joint type=\"revolute\">"), Error(&["the <joint> element at line 13 has no name attribute"])),
        // Bad values.
        ("negative mass", arm("<mass value=\"1\"/>", "<mass value=\"-1\"/>"), Note(&["link 'l1' is loaded for kinematics only", "line 4", "negative mass -1 kg"])),
        ("NaN mass", arm("<mass value=\"1\"/>", "<mass value=\"nan\"/>"), Error(&["link 'l1'", "line 4", "is not a finite number"])),
        ("non-numeric mass", arm("<mass value=\"1\"/>", "<mass value=\"abc\"/>"), Error(&["<mass value=\"abc\"> at line 4", "'abc' is not a number"])),
        ("mass without value", arm("<mass value=\"0.5\"/>", "<mass/>"), Error(&["link 'l2'", "<mass> at line 5 has no value attribute"])),
        ("negative inertia diagonal", arm("izz=\"0.01\"/></inertial></link>\n  <link name=\"l2\">", "izz=\"-0.01\"/></inertial></link>\n  <link name=\"l2\">"), Note(&["link 'l1' is loaded for kinematics only", "line 4", "not positive semidefinite"])),
        ("infinite inertia", arm("ixx=\"0.01\"", "ixx=\"inf\""), Error(&["link 'l1'", "<inertia ixx=\"inf\"> at line 4", "not a finite number"])),
        ("inertial without inertia", arm("<mass value=\"0.5\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/>", "<mass value=\"0.5\"/>"), Error(&["link 'l2' (line 5) has no <inertia> element"])),
        ("negative velocity", arm("velocity=\"2\"", "velocity=\"-2\""), Error(&["joint 'j1'", "<limit velocity=\"-2\"> at line 11 is negative"])),
        ("negative effort", arm("effort=\"5\"", "effort=\"-5\""), Error(&["joint 'j2'", "<limit effort=\"-5\"> at line 18 is negative"])),
        ("lower above upper", arm("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\""), Error(&["joint 'j1'", "<limit> at line 11 has lower = 1 above upper = -1"])),
        ("NaN limit", arm("upper=\"2\"", "upper=\"NaN\""), Error(&["joint 'j2'", "<limit upper=\"NaN\"> at line 18", "not a finite number"])),
        ("unknown joint type", arm("type=\"revolute\"", "type=\"revolut\""), Error(&["joint 'j1' (line 6) has the unknown type 'revolut' (did you mean 'revolute'?)"])),
        ("joint without type", arm("name=\"j2\" type=\"revolute\"", "name=\"j2\""), Error(&["joint 'j2' (line 13) has no type attribute"])),
        ("floating joint on the chain", arm("name=\"j2\" type=\"revolute\"", "name=\"j2\" type=\"floating\""), Error(&["joint 'j2' (line 13) is of type floating"])),
        ("origin with 2 numbers", arm("xyz=\"0 0 0.1\" rpy", "xyz=\"1 2\" rpy"), Error(&["joint 'j1'", "<origin xyz=\"1 2\"> at line 7", "expected 3 numbers, found 2"])),
        ("origin with a word", arm("xyz=\"0 0 0.3\"", "xyz=\"abc 0 0\""), Error(&["joint 'j2'", "<origin xyz=\"abc 0 0\"> at line 14", "'abc' is not a number"])),
        ("origin 1e400", arm("xyz=\"0 0 0.3\"", "xyz=\"0 0 1e400\""), Error(&["<origin xyz=\"0 0 1e400\"> at line 14", "not a finite number"])),
        ("origin nan", arm("rpy=\"0 0 0\"", "rpy=\"0 nan 0\""), Error(&["<origin rpy=\"0 nan 0\"> at line 7", "not a finite number"])),
        ("zero axis", arm("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>"), Error(&["joint 'j1' (line 6) has a zero or non-finite axis"])),
        ("two origins", arm("<parent link=\"l1\"/>", "<origin xyz=\"1 0 0\"/><parent link=\"l1\"/>"), Error(&["joint 'j2' has two <origin> elements (lines 14 and 15)"])),
        ("geometry without a shape", arm("<link name=\"base\"/>", "<link name=\"base\"><collision><geometry/></collision></link>"), Error(&["link 'base'", "<geometry> at line 3 has no <box>"])),
        ("very long attribute value", arm("xyz=\"0 0 0.3\"", &format!("xyz=\"{long_value}\"")), Error(&["joint 'j2'", "at line 14", "expected 3 numbers, found 500000"])),
        // Mimic joints.
        ("mimic on the chain", arm("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1 0\"/><mimic joint=\"j1\" multiplier=\"2\"/>"), Note(&["joint 'j2' on the chain mimics 'j1' (θ = 2·θ_j1 + 0)", "not a degree of freedom"])),
        ("mimic of an unknown joint", arm("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 1 0\"/><mimic joint=\"j9\"/>"), Note(&["joint 'j2': the <mimic> at line 17 names 'j9', which is not a joint of this URDF", "ignored, the joint moves on its own"])),
        ("mimic off the chain", arm_plus("  <link name=\"finger\"/>\n  <joint name=\"f\" type=\"prismatic\"><parent link=\"l1\"/><child link=\"finger\"/><limit lower=\"0\" upper=\"0.1\" effort=\"1\" velocity=\"1\"/>\n    <mimic joint=\"j1\"/></joint>"), Note(&["joint 'f' mimics 'j1' on the chain", "a branch that moves with it"])),
        // Valid variants: the same arm.
        ("robot without a name", arm("<robot name=\"arm\">", "<robot>"), Note(&["the <robot> element (line 2) has no name attribute"])),
        ("CRLF line endings", ARM.replace('\n', "\r\n"), SameArm),
        ("BOM", format!("\u{feff}{ARM}"), SameArm),
        ("comments and CDATA in odd places", arm("<parent link=\"base\"/>", "<!-- <parent link=\"x\"/> --><parent link=\"base\"><![CDATA[ <child link=\"y\"/> ]]></parent>").replace("</robot>", "<!-- </robot> --></robot><!-- after -->"), SameArm),
        ("unknown elements", arm_plus("  <gazebo reference=\"l1\"><material>Gazebo/Red</material></gazebo>\n  <transmission name=\"t\"><type>x</type></transmission>"), SameArm),
        ("xacro elements in a declared namespace", arm("<robot name=\"arm\">", "<robot name=\"arm\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\"><xacro:property name=\"pi\" value=\"3.14\"/>"), SameArm),
        ("a default namespace", arm("<robot name=\"arm\">", "<robot name=\"arm\" xmlns=\"http://example.com/urdf\">"), SameArm),
        ("a very long link name", ARM.replace("\"l2\"", &format!("\"{long_name}\"")), SameArm),
        ("URDF 1.2 with omitted velocity", arm("<robot name=\"arm\">", "<robot name=\"arm\" version=\"1.2\">").replace(" velocity=\"3\"", ""), SameArm),
    ]
}

/// Rz(q1)·Ry(q2) at (0, 0, 0.4): the tool of `ARM`.
fn arm_fk(q: [f64; 2]) -> Matrix4<f64> {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), q[0]) * Rotation3::from_axis_angle(&Vector3::y_axis(), q[1]);
    let mut t = r.to_homogeneous();
    t[(2, 3)] = 0.4;
    t
}

fn assert_same_arm(name: &str, l: &LoadedUrdf) {
    assert_eq!(l.model.dof(), 2, "{name}");
    for q in [[0.0, 0.0], [0.3, -0.7], [-1.0, 1.9]] {
        let t = l.model.fk_body(&q).unwrap().to_homogeneous();
        assert!((t - arm_fk(q)).abs().max() < 1e-12, "{name}: FK at {q:?}\n{t}");
    }
}

#[test]
fn each_hostile_text_ends_in_its_own_words() {
    let cases = cases();
    assert!(cases.len() >= 45, "{} cases", cases.len());
    let mut failures = Vec::new();
    for (name, text, expect) in &cases {
        let start = std::time::Instant::now();
        let r = load_str(text, None, None);
        assert!(start.elapsed().as_secs_f64() < 2.0, "{name}: took {:?}", start.elapsed());
        match (expect, r) {
            (Error(words), Err(e)) => {
                let m = e.to_string();
                if !words.iter().all(|w| m.contains(w)) || m.contains('\n') || m.len() > 400 {
                    failures.push(format!("{name}: expected {words:?}, got: {m}"));
                }
            }
            (Note(words), Ok(l)) => {
                if !l.notes.iter().any(|n| words.iter().all(|w| n.contains(w))) {
                    failures.push(format!("{name}: expected a note with {words:?}, got {:?}", l.notes));
                }
            }
            (SameArm, Ok(l)) => assert_same_arm(name, &l),
            (Error(words), Ok(_)) => failures.push(format!("{name}: loaded, expected an error with {words:?}")),
            (_, Err(e)) => failures.push(format!("{name}: expected it to load, got: {e}")),
        }
    }
    assert!(failures.is_empty(), "{} of {} cases:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

#[test]
fn the_minimal_arm_loads_with_its_fk() {
    let l = load_str(ARM, None, None).unwrap();
    assert_eq!((l.base.as_str(), l.tip.as_str(), l.robot_name.as_str()), ("base", "l2", "arm"));
    assert_eq!(l.joint_names, ["j1", "j2"]);
    assert_same_arm("ARM", &l);
    assert!(l.notes.is_empty(), "{:?}", l.notes);
}

#[test]
fn the_sawyer_loads_with_the_fk_of_the_builtin_model() {
    // The old loader (urdf-rs's parser) matched the built-in model to 1e-12 on this file
    // (tests/urdf.rs); the new reader must too, at several configurations.
    let l = load_file(ASSET, None, None).unwrap();
    let builtin = robots::sawyer();
    for q in [[0.0; 7], [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7], [-1.5, 1.0, -2.0, 2.5, -3.0, 1.5, -0.5]] {
        let a = l.model.fk_body(&q).unwrap().to_homogeneous();
        let b = builtin.fk_body(&q).unwrap().to_homogeneous();
        assert!((a - b).abs().max() < 1e-12, "q = {q:?}");
    }
    // And the same file through a CRLF/BOM/comment disguise.
    let text = std::fs::read_to_string(ASSET).unwrap();
    let disguised = format!("\u{feff}{}", text.replace('\n', "\r\n").replace("<joint ", "<!-- - --><joint "));
    let d = load_str(&disguised, None, None).unwrap();
    let q = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7];
    let a = l.model.fk_body(&q).unwrap().to_homogeneous();
    assert!((a - d.model.fk_body(&q).unwrap().to_homogeneous()).abs().max() < 1e-15);
}

#[test]
fn deep_nesting_is_refused_without_recursion() {
    // A 512 KiB stack: a parser that recursed per element would overflow it long before 200 000
    // levels (and near 12 500). (256 KiB no longer holds the loader's frames since a model has
    // room for 32 tree joints: 46 KB a model instead of 29 KB.)
    let handle = std::thread::Builder::new()
        .stack_size(512 << 10)
        .spawn(|| {
            let mut out = Vec::new();
            for text in [nested(12_500), nested(200_000), "<robot>".repeat(12_500), nested(256), nested(255)] {
                out.push(load_str(&text, None, None).map(|_| ()).map_err(|e| e.to_string()));
            }
            out
        })
        .unwrap();
    let out = handle.join().unwrap();
    assert!(nested(12_500).len() > 85_000);
    for r in &out[..4] {
        let e = r.as_ref().unwrap_err();
        assert!(e.contains("elements nested deeper than 256 levels (line 1)"), "{e}");
    }
    // 255 levels below <robot> is 256 in all: accepted by the reader (and then has no links).
    assert!(out[4].as_ref().unwrap_err().contains("defines no links"), "{:?}", out[4]);
}

#[test]
fn a_long_chain_of_fixed_joints_is_walked_without_recursion() {
    // 40 000 links welded in a line after one revolute joint: loads in a 1 MiB stack (a walk
    // recursing per link would need more; the model itself takes ~200 KiB of it in a debug
    // build), the frames beyond the model's limit are noted.
    let mut s = String::from(
        "<robot name=\"long\"><link name=\"l0\"/><link name=\"l1\"/>\n<joint name=\"j\" type=\"continuous\"><parent link=\"l0\"/><child link=\"l1\"/></joint>\n",
    );
    for i in 2..40_000 {
        s.push_str(&format!("<link name=\"l{i}\"/><joint name=\"w{i}\" type=\"fixed\"><origin xyz=\"0 0 0.001\"/><parent link=\"l{}\"/><child link=\"l{i}\"/></joint>\n", i - 1));
    }
    s.push_str("</robot>");
    let l = std::thread::Builder::new()
        .stack_size(1 << 20)
        .spawn(move || load_str(&s, None, None))
        .unwrap()
        .join()
        .unwrap()
        .unwrap();
    assert_eq!(l.model.dof(), 1);
    assert!((l.model.tool_home().translation.z - 39_998.0 * 0.001).abs() < 1e-9);
    assert!(l.notes.iter().any(|n| n.contains("link frames after")), "{:?}", l.notes);
}

#[test]
fn the_fuzzing_regressions_end_as_recorded_in_fuzz_readme() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fuzz/regressions/urdf/");
    let read = |name: &str| std::fs::read_to_string(format!("{dir}{name}")).unwrap();
    // Finding 1: RustyXML panicked; the reader says where the XML is malformed.
    let e = load_str(&read("unbound_namespace_prefix.urdf"), None, None).unwrap_err().to_string();
    assert!(e.contains("is not well-formed XML") && e.contains("line 1, column 13"), "{e}");
    // Finding 2: the export of a tip after a movable joint loads back.
    let l = load_str(&read("tip_after_movable_joint.urdf"), None, None).unwrap();
    let back = load_str(&poe_io::urdf::to_urdf(&l.model, &l.robot_name), None, None).unwrap();
    assert_eq!(back.model.dof(), l.model.dof());
    // Finding 3: a loop off the root is a cycle, named.
    let e = load_str(&read("loop_off_the_root.urdf"), None, None).unwrap_err().to_string();
    assert!(e.contains("the joints form a cycle: right_l4 → right_l5 → right_l6 → right_l4"), "{e}");
}

#[test]
fn a_long_unknown_link_name_among_many_long_names_is_fast() {
    // "Did you mean" compares names by edit distance: bounded, or this would take hours.
    let long = |c: char, i: usize| format!("{}{i}", c.to_string().repeat(5_000));
    let mut s = String::from("<robot name=\"r\">\n");
    for i in 0..500 {
        s.push_str(&format!("<link name=\"{}\"/>\n", long('a', i)));
    }
    s.push_str(&format!(
        "<joint name=\"j\" type=\"fixed\"><parent link=\"{}\"/><child link=\"{}\"/></joint>\n</robot>",
        long('b', 0),
        long('a', 1)
    ));
    let start = std::time::Instant::now();
    let e = load_str(&s, None, None).unwrap_err().to_string();
    assert!(start.elapsed().as_secs_f64() < 2.0, "{:?}", start.elapsed());
    assert!(
        e.contains("joint 'j': the parent link 'bbbb") && e.contains("(line 502) is not defined"),
        "{}",
        &e[..200.min(e.len())]
    );
}

#[test]
fn exported_names_are_escaped_and_unique() {
    // Fuzzing: a joint named "right_j&amp;3" (read as "right_j&3") was written back raw, and the
    // export did not parse. Names with XML characters, names equal in their first 63 bytes (poe
    // keeps 63), a chain link named "base" and a joint named like the tool's fixed joint.
    let long = "x".repeat(70);
    let text = ARM
        .replacen("name=\"arm\"", "name=\"a&amp;b &lt;c&gt; &quot;q&quot;\"", 1)
        .replacen("name=\"j1\"", "name=\"l2_fixed\"", 1)
        .replace("\"base\"", "\"world\"")
        .replace("\"l1\"", &format!("\"{long}1\""))
        .replace("\"l2\"", &format!("\"{long}2\""))
        .replacen("name=\"j2\"", "name=\"j&amp;2\"", 1);
    let text = text.replace(&format!("\"{long}1\""), "\"base\"");
    let l = load_str(&text, None, None).unwrap();
    assert_eq!(l.robot_name, "a&b <c> \"q\"");
    let out = poe_io::urdf::to_urdf(&l.model, &l.robot_name);
    let back = load_str(&out, None, None).unwrap_or_else(|e| panic!("{e}\n{out}"));
    assert_eq!(back.robot_name, l.robot_name);
    assert_eq!(back.joint_names[1], "j&2");
    let q = [0.3, -0.7];
    let (a, b) = (l.model.fk_body(&q).unwrap(), back.model.fk_body(&q).unwrap());
    assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-12);
    // Two links whose names agree in their first 63 bytes.
    let twins = ARM.replace("\"l1\"", &format!("\"{long}1\"")).replace("\"l2\"", &format!("\"{long}2\""));
    let l = load_str(&twins, None, None).unwrap();
    let out = poe_io::urdf::to_urdf(&l.model, "twins");
    assert_eq!(load_str(&out, None, None).unwrap_or_else(|e| panic!("{e}\n{out}")).model.dof(), 2);
}
