//! The loader on hostile and on real-world input: overflowing values, duplicate elements,
//! foreign namespaces, links in place of files, old line endings, ROS-style frame links and
//! vendor inertias, and a linear-time tree build.

// ModelError is the loader's cold, documented error type; its size is fine here.
#![allow(clippy::result_large_err)]

use flexjoint_model::error::WarningKind;
use flexjoint_model::model::exact_cos_sin;
use flexjoint_model::{ErrorKind, ModelError, RobotModel};
use std::path::Path;

const ROBOT: &str = r#"<robot name="t">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
</robot>"#;

const ENTRY: &str = "gear_ratio = 100\nrotor_inertia = 1e-4\nstiffness = 1e4\ntransmission_damping = 1\nlink_damping = 1\nmotor_damping = 1e-3\ntorque_constant = 0.5\nfriction_max = 0.1\nfriction_speed = 20\n";

fn with(from: &str, to: &str) -> String {
    assert!(ROBOT.contains(from), "{from}");
    ROBOT.replacen(from, to, 1)
}

fn load(urdf: &str) -> Result<RobotModel, ModelError> {
    RobotModel::from_sources(Path::new("r.urdf"), urdf, None)
}

fn err(urdf: &str) -> String {
    match load(urdf) {
        Ok(m) => panic!("must be rejected ({} joints loaded)", m.dof()),
        Err(e) => e.to_string(),
    }
}

fn table_err(table: &str) -> String {
    RobotModel::from_sources(Path::new("r.urdf"), ROBOT, Some((Path::new("t.toml"), table)))
        .expect_err("must be rejected")
        .to_string()
}

fn two_entries() -> String {
    format!("[joints.j1]\n{ENTRY}\n[joints.j2]\n{ENTRY}")
}

#[test]
fn values_that_would_overflow_the_dynamics_are_rejected() {
    let e = err(&with(
        r#"<axis xyz="0 0 1"/><limit"#,
        r#"<axis xyz="0 0 1e160"/><limit"#,
    ));
    assert!(
        e.contains("r.urdf:3: joint 'j1'") && e.contains("`1e160` exceeds the supported magnitude 1e12"),
        "{e}"
    );
    let e = err(&with(r#"<mass value="1"/>"#, r#"<mass value="1e200"/>"#));
    assert!(e.contains("link 'a'") && e.contains("`1e200` exceeds"), "{e}");
    let e = err(&with(
        r#"<origin xyz="1 0 0"/>"#,
        r#"<origin xyz="1 0 0" rpy="0 0 1e13"/>"#,
    ));
    assert!(e.contains("joint 'j2'") && e.contains("rpy"), "{e}");
    // Large but representable axes are normalized, not flushed to zero.
    let m = load(&with(r#"<axis xyz="0 0 1"/><limit"#, r#"<axis xyz="0 0 1e11"/><limit"#)).unwrap();
    assert_eq!(m.joints[0].axis, nalgebra::Vector3::new(0.0, 0.0, 1.0));
    // Limits may use huge stand-ins for "unlimited".
    assert!(load(&with(r#"lower="-1" upper="1""#, r#"lower="-1e300" upper="1e300""#)).is_ok());

    let e = table_err(&format!("gravity = [1e308, 0, 0]\n{}", two_entries()));
    assert!(
        e.contains("t.toml:1: gravity") && e.contains("1e308") || e.contains("100000000"),
        "{e}"
    );
    let e = table_err(&two_entries().replacen("gear_ratio = 100", "gear_ratio = 1e200", 1));
    assert!(
        e.contains("t.toml:2: table entry 'j1': `gear_ratio`") && e.contains("supported magnitude"),
        "{e}"
    );
}

#[test]
fn huge_rpy_angles_are_not_snapped_to_the_wrong_quadrant() {
    for angle in [1e16, 1e18, -3e19, 1e20, 123456789.0] {
        assert_eq!(exact_cos_sin(angle), (angle.cos(), angle.sin()), "{angle}");
    }
    // Small multiples of π/2 are still exact.
    let q = std::f64::consts::FRAC_PI_2;
    assert_eq!(exact_cos_sin(3.0 * q), (0.0, -1.0));
    assert_eq!(exact_cos_sin(-2.0 * q + 1e-12), (-1.0, 0.0));
    assert_eq!(exact_cos_sin(1000.0 * q), (1.0, 0.0));
}

#[test]
fn a_second_element_is_an_error_naming_both_lines() {
    let cases = [
        (
            with(
                "<inertial><mass",
                "<inertial><mass value=\"2\"/></inertial>\n<inertial><mass",
            ),
            "r.urdf:5: link 'a': a second <inertial> (the first is at line 4)",
        ),
        (
            with(r#"<mass value="1"/>"#, "<mass value=\"1\"/>\n<mass value=\"3\"/>"),
            "r.urdf:5: link 'a': a second <mass> (the first is at line 4)",
        ),
        (
            with(
                r#"<axis xyz="0 0 1"/><limit"#,
                "<axis xyz=\"0 0 1\"/>\n<axis xyz=\"1 0 0\"/><limit",
            ),
            "r.urdf:4: joint 'j1': a second <axis> (the first is at line 3)",
        ),
        (
            with(
                r#"<origin xyz="1 0 0"/>"#,
                "<origin xyz=\"1 0 0\"/>\n<origin xyz=\"2 0 0\"/>",
            ),
            "r.urdf:6: joint 'j2': a second <origin> (the first is at line 5)",
        ),
        (
            with(r#"<child link="a"/>"#, "<child link=\"a\"/>\n<child link=\"b\"/>"),
            "r.urdf:4: joint 'j1': a second <child> (the first is at line 3)",
        ),
    ];
    for (urdf, expected) in cases {
        let e = err(&urdf);
        assert!(e.contains(expected), "expected `{expected}` in `{e}`");
    }
}

#[test]
fn foreign_namespace_elements_are_not_urdf() {
    // A <link> and a <joint> of another vocabulary (gazebo plugins, xacro leftovers) are skipped:
    // read as URDF they would be a second root and an unknown link.
    let urdf = with(
        "<link name=\"base\"/>",
        "<link name=\"base\"/>\n<g:link xmlns:g=\"urn:other\" name=\"ghost\"/>\n<g:joint xmlns:g=\"urn:other\" name=\"x\" type=\"fixed\"><g:parent link=\"nowhere\"/></g:joint>",
    );
    let m = load(&urdf).expect("foreign elements are ignored");
    assert_eq!(m.joint_names(), ["j1", "j2"]);
    // Inside a URDF element too: a foreign <inertial> is not a second one.
    let urdf = with("<inertial><mass", "<x:inertial xmlns:x=\"urn:x\"/><inertial><mass");
    assert_eq!(load(&urdf).unwrap().joints[0].body.mass, 1.0);
}

#[test]
fn an_empty_robot_says_so() {
    let e = err(r#"<robot name="empty"></robot>"#);
    assert!(e.contains("the URDF has no <link>"), "{e}");
    let e = load(r#"<robot name="e"/>"#).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NoLinks);
}

#[test]
fn duplicate_toml_keys_are_named() {
    let t = two_entries().replacen("stiffness = 1e4", "stiffness = 1e4\nstiffness = 2e4", 1);
    let e = table_err(&t);
    assert!(e.contains("t.toml:5") && e.contains("stiffness"), "{e}");
}

#[test]
fn line_numbers_count_cr_and_crlf_line_endings() {
    let bad = with(r#"<mass value="1"/>"#, r#"<mass value="-1"/>"#);
    for eol in ["\r", "\r\n", "\n"] {
        let text = bad.replace('\n', eol);
        let e = err(&text);
        assert!(e.starts_with("r.urdf:4: link 'a'"), "{eol:?}: {e}");
        let xml_error = text.replace(r#"<link name="b">"#, "<link name=b>");
        assert!(
            err(&xml_error).starts_with("r.urdf:6: malformed XML"),
            "{eol:?}: {}",
            err(&xml_error)
        );
        let t = two_entries()
            .replacen("stiffness = 1e4", "stiffness = -1", 2)
            .replace('\n', eol);
        let e = table_err(&t);
        if eol == "\r" {
            // TOML allows only LF and CRLF; the parser says so, at the first line end.
            assert!(e.starts_with("t.toml:") && e.contains("carriage return"), "{e}");
        } else {
            assert!(e.starts_with("t.toml:4: table entry 'j1'"), "{eol:?}: {e}");
        }
    }
}

#[cfg(unix)]
#[test]
fn a_table_link_that_leads_nowhere_is_an_error_not_a_rigid_model() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("robot.urdf"), ROBOT).unwrap();
    let table = dir.path().join("transmissions.toml");
    std::os::unix::fs::symlink(dir.path().join("missing.toml"), &table).unwrap();
    let e = RobotModel::load_dir(dir.path()).unwrap_err();
    assert!(e.to_string().contains("transmissions.toml: cannot read file"), "{e}");
    std::fs::remove_file(&table).unwrap();
    std::os::unix::fs::symlink(&table, &table).unwrap(); // a loop
    let e = RobotModel::load_dir(dir.path()).unwrap_err();
    assert!(e.to_string().contains("transmissions.toml: cannot read file"), "{e}");
    std::fs::remove_file(&table).unwrap();
    let m = RobotModel::load_dir(dir.path()).unwrap();
    assert!(m.transmissions.is_none(), "no entry at all is the rigid model");
}

#[test]
fn mass_zero_frame_links_are_massless() {
    // ROS exports tool frames as <inertial> with mass 0 and a zero inertia (UR's ee_link).
    let frame = r#"<joint name="tool" type="fixed"><parent link="b"/><child link="ee"/><origin xyz="0.3 0 0"/></joint>
  <link name="ee"><inertial><mass value="0"/><origin xyz="0.1 0 0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
</robot>"#;
    let m = load(&ROBOT.replace("</robot>", frame)).expect("a mass-0 frame link loads");
    let plain = load(ROBOT).unwrap();
    assert_eq!(m.joints[1].body, plain.joints[1].body);
    assert_eq!(m.joints[1].links, ["b", "ee"]);
    // A massless body with rotational inertia keeps it (as Pinocchio does).
    let m = load(&with(r#"<mass value="1"/>"#, r#"<mass value="0"/>"#)).unwrap();
    assert_eq!(m.joints[0].body.mass, 0.0);
    assert_eq!(m.joints[0].body.inertia[(2, 2)], 0.1);
}

#[test]
fn inertia_round_off_is_accepted_and_real_violations_are_not() {
    let inertia = |ixx: &str, iyy: &str, izz: &str| {
        with(
            r#"<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>"#,
            &format!(r#"<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>"#),
        )
    };
    let m = load(&inertia("-2e-22", "3e-6", "3e-6")).unwrap();
    assert!(
        m.warnings.is_empty(),
        "round-off is not worth a warning: {:?}",
        m.warnings
    );
    // Numerically zero tensors (icub's heads: ±2.4e-35) are zero.
    let zero_ish = with(
        r#"<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>"#,
        r#"<inertia ixx="0" ixy="2.40741e-35" ixz="0" iyy="0" iyz="0" izz="0"/>"#,
    );
    assert!(load(&zero_ish).unwrap().warnings.is_empty());
    let e = err(&inertia("-1e-8", "3e-6", "3e-6"));
    assert!(
        e.contains("link 'a': inertia tensor has a negative moment about a link axis (ixx = -1e-8)"),
        "{e}"
    );
    // Positive diagonal, indefinite (tiago's antennas, romeo's body): a warning naming it.
    let indefinite = with(
        r#"<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>"#,
        r#"<inertia ixx="0.0564204" ixy="7.26322e-05" ixz="-0.0575115" iyy="0.0521042" iyz="-3.39086e-05" izz="0.021185"/>"#,
    );
    let m = load(&indefinite).expect("loads with a warning");
    assert_eq!(m.warnings.len(), 1);
    assert!(matches!(m.warnings[0].kind, WarningKind::InertiaNotPsd { moments } if moments[0] < -0.02));
    let text = m.warnings[0].to_string();
    assert!(
        text.starts_with("r.urdf:4: link 'a': inertia tensor is not positive semi-definite"),
        "{text}"
    );
}

#[test]
fn triangle_inequality_violations_are_warnings_naming_link_and_moments() {
    let urdf = with(
        r#"<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>"#,
        r#"<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.2004"/>"#,
    );
    let m = load(&urdf).expect("a vendor inertia loads");
    assert_eq!(m.warnings.len(), 1);
    let w = &m.warnings[0];
    assert_eq!(w.item, "link 'a'");
    let WarningKind::InertiaTriangle { moments, excess } = w.kind else {
        panic!("{w}")
    };
    assert_eq!(moments, [0.1, 0.1, 0.2004]);
    assert!((excess - 0.0004 / 0.2004).abs() < 1e-12, "{excess}");
    let text = w.to_string();
    assert!(
        text.starts_with("r.urdf:4: link 'a': inertia tensor violates the triangle inequality"),
        "{text}"
    );
    assert!(load(ROBOT).unwrap().warnings.is_empty());
}

/// A chain of `n` revolute joints, each link with a fixed child frame.
fn chain(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\"><link name=\"l0\"/>\n");
    for k in 1..=n {
        s += &format!(
            "<joint name=\"j{k}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{k}\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/></joint>\n<link name=\"l{k}\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>\n",
            k - 1
        );
    }
    s + "</robot>"
}

#[test]
fn a_twenty_thousand_joint_chain_loads_in_order() {
    // Quadratic before (a children scan per link and a line count from the file start per
    // item); the timing is in `cargo bench -p flexjoint-model`, this checks the result.
    let m = load(&chain(20_000)).unwrap();
    assert_eq!(m.dof(), 20_000);
    assert_eq!(m.joints[19_999].name, "j20000");
    assert_eq!(m.joints[19_999].parent, Some(19_998));
    let mut bad = chain(20_000);
    let last = bad.rfind(r#"<mass value="1"/>"#).unwrap();
    bad.replace_range(last..last + 17, r#"<mass value="-1"/>"#);
    let e = err(&bad);
    assert!(e.starts_with("r.urdf:40001: link 'l20000'"), "{e}");
}

/// ROBOT with a third joint `j3` (child `c`) carrying `mimic`, and optionally j2 made fixed.
fn with_mimic(mimic: &str) -> String {
    ROBOT.replace(
        "</robot>",
        &format!(
            r#"  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><limit lower="-1" upper="1"/>
    {mimic}</joint>
  <link name="c"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
</robot>"#
        ),
    )
}

#[test]
fn mimic_joints_follow_their_master_and_bad_ones_are_located() {
    use flexjoint_model::Coordinate;
    let m = load(&with_mimic(r#"<mimic joint="j1" multiplier="-2" offset="0.5"/>"#)).unwrap();
    assert_eq!((m.dof(), m.joints.len()), (2, 3));
    assert_eq!(m.joint_names(), ["j1", "j2"]);
    assert_eq!(
        m.joints[2].coordinate,
        Coordinate::Mimic {
            master: 0,
            multiplier: -2.0,
            offset: 0.5
        }
    );
    // The URDF's defaults: multiplier 1, offset 0.
    let m = load(&with_mimic(r#"<mimic joint="j2"/>"#)).unwrap();
    assert_eq!(m.joints[2].coordinate.affine(), (1, 1.0, 0.0));

    let e = err(&with_mimic(r#"<mimic joint="nope"/>"#));
    assert!(
        e.contains(r#"r.urdf:8: joint 'j3': <mimic joint="nope">: no joint of that name"#),
        "{e}"
    );
    // A prefix renamed in the joints but not in the <mimic> (as alex_psyonic_hands has it).
    let e = err(&with_mimic(r#"<mimic joint="1"/>"#));
    assert!(
        e.contains(r#"<mimic joint="1">: no joint of that name (joints whose name ends in it: j1)"#),
        "{e}"
    );
    let e = err(&with_mimic("<mimic/>"));
    assert!(
        e.contains("r.urdf:8: joint 'j3': missing attribute `joint` on <mimic>"),
        "{e}"
    );
    let e = err(&with_mimic(r#"<mimic joint="j1" multiplier="nan"/>"#));
    assert!(
        e.contains("r.urdf:8: joint 'j3': attribute `multiplier` = \"nan\": `nan` is not finite"),
        "{e}"
    );
    let e = err(&with_mimic(r#"<mimic joint="j3"/>"#));
    assert!(e.contains("the mimic joints form a cycle (j3 → j3)"), "{e}");
    // j2 mimics j3 and j3 mimics j2: a cycle of two, reported at the <mimic> that closes it.
    let two = with_mimic(r#"<mimic joint="j2"/>"#).replace(
        r#"<origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>"#,
        r#"<origin xyz="1 0 0"/><axis xyz="0 0 1"/><mimic joint="j3"/></joint>"#,
    );
    let e = err(&two);
    assert!(
        e.contains("r.urdf:8: joint 'j3'") && e.contains("cycle (j2 → j3 → j2)"),
        "{e}"
    );
    // A mimic of a fixed joint is an error; a fixed joint's own <mimic> is ignored with a warning.
    let fixed =
        with_mimic(r#"<mimic joint="j2"/>"#).replace(r#"name="j2" type="continuous""#, r#"name="j2" type="fixed""#);
    let e = err(&fixed);
    assert!(
        e.contains(r#"joint 'j3': <mimic joint="j2">: that joint is fixed"#),
        "{e}"
    );
    let on_fixed = ROBOT.replace(
        r#"name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>"#,
        r#"name="j2" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/><mimic joint="j1"/>"#,
    );
    let m = load(&on_fixed).unwrap();
    assert_eq!(m.dof(), 1);
    assert!(
        matches!(&m.warnings[..], [w] if matches!(&w.kind, WarningKind::MimicOnFixed(j) if j == "j1")),
        "{:?}",
        m.warnings
    );
}

#[test]
fn a_mimic_joint_takes_no_table_entry() {
    let urdf = with_mimic(r#"<mimic joint="j1"/>"#);
    let table = |t: &str| RobotModel::from_sources(Path::new("r.urdf"), &urdf, Some((Path::new("t.toml"), t)));
    let m = table(&two_entries()).unwrap();
    assert_eq!(m.transmissions.as_ref().map(Vec::len), Some(2));
    let e = table(&format!("{}\n[joints.j3]\n{ENTRY}", two_entries()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("t.toml:") && e.contains("table entry 'j3': joint `j3` mimics `j1`"),
        "{e}"
    );
}

#[test]
fn a_twenty_thousand_joint_mimic_chain_loads_in_linear_time() {
    // Every joint mimics the one before: one coordinate, composed multipliers 1.
    let mut s = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
    for i in 1..=20_000 {
        let mimic = if i > 1 {
            format!("<mimic joint=\"j{}\"/>", i - 1)
        } else {
            String::new()
        };
        s += &format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\"/>{mimic}</joint>\n<link name=\"l{i}\"/>\n",
            i - 1
        );
    }
    s += "</robot>\n";
    let t = std::time::Instant::now();
    let m = load(&s).unwrap();
    assert_eq!((m.dof(), m.joints.len()), (1, 20_000));
    assert_eq!(m.joints[19_999].coordinate.affine(), (0, 1.0, 0.0));
    assert!(t.elapsed().as_secs_f64() < 5.0, "{:?}", t.elapsed());
}
