//! Model loading: the built-in descriptions, fixed-joint merging, ordering, and
//! every validation error with its message.

use approx::assert_relative_eq;
use flexjoint_model::{ErrorKind, JointKind, ModelError, RobotModel};
use std::path::Path;

/// The built-in descriptions of this source tree.
fn descriptions() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot-descriptions")
}

fn load(name: &str) -> RobotModel {
    RobotModel::load_dir(&descriptions().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn urdf_err(urdf: &str) -> ModelError {
    RobotModel::from_sources(Path::new("bad.urdf"), urdf, None).expect_err("must be rejected")
}

fn table_err(urdf: &str, table: &str) -> ModelError {
    RobotModel::from_sources(Path::new("r.urdf"), urdf, Some((Path::new("t.toml"), table)))
        .expect_err("must be rejected")
}

const TWO_LINKS: &str = r#"<robot name="t">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 0 2"/></joint>
  <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
</robot>"#;

const ENTRY: &str = "gear_ratio = 100\nrotor_inertia = 1e-4\nstiffness = 1e4\ntransmission_damping = 1\nlink_damping = 1\nmotor_damping = 1e-3\ntorque_constant = 0.5\nfriction_max = 0.1\nfriction_speed = 20\n";

fn table(entries: &[(&str, &str)]) -> String {
    entries
        .iter()
        .map(|(j, body)| format!("[joints.{j}]\n{body}\n"))
        .collect()
}

fn msg(e: &ModelError) -> String {
    e.to_string()
}

#[test]
fn builtin_descriptions_load() {
    let scara2 = load("scara2");
    assert_eq!(scara2.joint_names(), ["joint1", "joint2"]);
    assert!(scara2.joints.iter().all(|j| j.kind == JointKind::Revolute));
    assert_eq!(scara2.joints[1].limits, Some((-2.5, 2.5)));
    let t = scara2.transmissions.as_ref().expect("scara2 has a table");
    assert_eq!(t[0].gear_ratio, 100.0);
    assert_eq!(t[1].stiffness, 1.2e4);
    assert_relative_eq!(t[0].reflected_rotor_inertia(), 3.0, max_relative = 1e-12);
    assert_eq!(scara2.gravity, nalgebra::Vector3::new(0.0, 0.0, -9.81));

    let rr = load("rr_vertical");
    assert_eq!(rr.joint_names(), ["shoulder", "elbow"]);
    assert_eq!(rr.joints[0].axis, nalgebra::Vector3::new(0.0, 1.0, 0.0));

    let s4 = load("scara4");
    assert_eq!(s4.dof(), 4);
    assert_eq!(s4.joints[2].kind, JointKind::Prismatic);
    assert_eq!(s4.joints[3].links, ["flange", "gripper"]);

    let ur5 = load("ur5");
    assert_eq!(ur5.dof(), 6);
    let masses: Vec<f64> = ur5.joints.iter().map(|j| j.body.mass).collect();
    assert_eq!(masses, [3.7, 8.393, 2.33, 1.219, 1.219, 0.1879]);
    assert_eq!(ur5.ground_links, ["base_link"]);
    // DH α = π/2 of the fixed joint dh1 folds into joint 2's origin as an exact rotation.
    let r = ur5.joints[1].origin.rotation;
    assert_eq!(r, nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0));
    assert_eq!(
        ur5.joints[1].origin.translation,
        nalgebra::Vector3::new(0.0, 0.0, 0.089159)
    );
}

#[test]
fn fixed_joint_merge_matches_parallel_axis_theorem() {
    // scara2 link2 (6 kg, COM x = 0.15) + payload (2 kg at x = 0.3), by hand:
    // COM = (6·0.15 + 2·0.3)/8 = 0.1875; both offsets lie along x, so
    // Ixx = 0.005 + 0.001, Iyy = Izz = 0.06 + 6·0.0375² + 0.001 + 2·0.1125² = 0.09475.
    let m = load("scara2");
    let b = m.joints[1].body;
    assert_relative_eq!(b.mass, 8.0, max_relative = 1e-15);
    assert_relative_eq!(b.com.x, 0.1875, max_relative = 1e-15);
    assert_relative_eq!(b.inertia[(0, 0)], 0.006, max_relative = 1e-12);
    assert_relative_eq!(b.inertia[(1, 1)], 0.09475, max_relative = 1e-12);
    assert_relative_eq!(b.inertia[(2, 2)], 0.09475, max_relative = 1e-12);
    assert_eq!(b.inertia[(0, 1)], 0.0);

    // scara4 flange (0.5 kg at (0,0,-0.02)) + gripper (1 kg at (0.05,0,-0.05), turned 0.5 rad
    // about z, principal moments 0.001, 0.0015, 0.001). By hand: COM = (1/30, 0, -0.04);
    // flange offset d_f = (-1/30, 0, 0.02), gripper offset d_g = (1/60, 0, -0.01).
    let s4 = load("scara4");
    let b = s4.joints[3].body;
    let (c, s) = (0.5f64.cos(), 0.5f64.sin());
    let g_xx = 0.001 * c * c + 0.0015 * s * s;
    let g_yy = 0.001 * s * s + 0.0015 * c * c;
    let g_xy = (0.001 - 0.0015) * c * s;
    let ixx = 0.0004 + 0.5 * 0.02f64.powi(2) + g_xx + 1.0 * 0.01f64.powi(2);
    let iyy =
        0.0004 + 0.5 * ((1.0f64 / 30.0).powi(2) + 0.02f64.powi(2)) + g_yy + ((1.0f64 / 60.0).powi(2) + 0.01f64.powi(2));
    let izz = 0.0003 + 0.5 * (1.0f64 / 30.0).powi(2) + 0.001 + (1.0f64 / 60.0).powi(2);
    let ixz = -(0.5 * (-1.0 / 30.0) * 0.02 + 1.0 * (1.0 / 60.0) * (-0.01));
    assert_relative_eq!(b.mass, 1.5, max_relative = 1e-15);
    assert_relative_eq!(b.com.x, 1.0 / 30.0, max_relative = 1e-12);
    assert_relative_eq!(b.com.z, -0.04, max_relative = 1e-12);
    assert_relative_eq!(b.inertia[(0, 0)], ixx, max_relative = 1e-12);
    assert_relative_eq!(b.inertia[(1, 1)], iyy, max_relative = 1e-12);
    assert_relative_eq!(b.inertia[(2, 2)], izz, max_relative = 1e-12);
    assert_relative_eq!(b.inertia[(0, 1)], g_xy, max_relative = 1e-12);
    assert_relative_eq!(b.inertia[(0, 2)], ixz, max_relative = 1e-12);
    assert_relative_eq!(b.inertia, b.inertia.transpose());
}

#[test]
fn fixed_joints_fold_into_child_joint_origins() {
    let urdf = r#"<robot name="t"><link name="base"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
      <link name="a"/>
      <joint name="f" type="fixed"><parent link="a"/><child link="bracket"/><origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/></joint>
      <link name="bracket"/>
      <joint name="j2" type="revolute"><parent link="bracket"/><child link="b"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
      <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
    </robot>"#;
    let m = RobotModel::from_sources(Path::new("t.urdf"), urdf, None).unwrap();
    assert_eq!(m.joints[1].parent, Some(0));
    // bracket is rotated 90° about z, so j2's 0.5 m along its x is +y of body a.
    assert_eq!(m.joints[1].origin.translation, nalgebra::Vector3::new(1.0, 0.5, 0.0));
    assert_eq!(m.joints[0].body.mass, 0.0, "links without <inertial> are massless");
}

#[test]
fn joint_order_is_depth_first_children_in_file_order() {
    let inertial =
        r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;
    let j = |name: &str, p: &str, c: &str| {
        format!(
            r#"<joint name="{name}" type="continuous"><parent link="{p}"/><child link="{c}"/><axis xyz="0 0 1"/></joint>"#
        )
    };
    // base ─ left ─ left2 ; base ─ right ─ right2, with the joints listed out of order.
    let urdf = format!(
        r#"<robot name="tree"><link name="base"/>{}{}{}{}<link name="left">{inertial}</link><link name="left2">{inertial}</link><link name="right">{inertial}</link><link name="right2">{inertial}</link></robot>"#,
        j("jl", "base", "left"),
        j("jr2", "right", "right2"),
        j("jr", "base", "right"),
        j("jl2", "left", "left2"),
    );
    let m = RobotModel::from_sources(Path::new("tree.urdf"), &urdf, None).unwrap();
    assert_eq!(m.joint_names(), ["jl", "jl2", "jr", "jr2"]);
    assert_eq!(
        m.joints.iter().map(|j| j.parent).collect::<Vec<_>>(),
        [None, Some(0), None, Some(2)]
    );
    assert!(m.transmissions.is_none(), "a URDF alone is a rigid model");
}

#[test]
fn axis_is_normalised_and_rigid_model_is_valid() {
    let m = RobotModel::from_sources(Path::new("t.urdf"), TWO_LINKS, None).unwrap();
    assert_eq!(m.joints[1].axis, nalgebra::Vector3::new(0.0, 0.0, 1.0));
    assert_eq!(m.joints[1].kind, JointKind::Continuous);
    assert_eq!(m.joints[0].kind, JointKind::Revolute);
}

fn replace(from: &str, to: &str) -> String {
    assert!(TWO_LINKS.contains(from), "{from}");
    TWO_LINKS.replacen(from, to, 1)
}

#[test]
fn urdf_errors_name_file_item_and_value() {
    let cases: Vec<(String, &str)> = vec![
        (
            replace(r#"<mass value="1"/>"#, r#"<mass value="-2"/>"#),
            "bad.urdf:4: link 'a': mass -2 kg is negative",
        ),
        (
            replace(r#"<mass value="1"/>"#, r#"<mass value="NaN"/>"#),
            "attribute `value` = \"NaN\": `NaN` is not finite",
        ),
        (
            replace(r#"<origin xyz="1 0 0"/>"#, r#"<origin xyz="1 0 0 junk"/>"#),
            "joint 'j2': attribute `xyz` = \"1 0 0 junk\": expected 3 number(s), found more",
        ),
        (
            replace(r#"<origin xyz="1 0 0"/>"#, r#"<origin xyz="1 x 0"/>"#),
            "`x` is not a number",
        ),
        (
            replace(r#"<origin xyz="1 0 0"/>"#, r#"<origin xyz="1 0"/>"#),
            "expected 3 number(s), found 2",
        ),
        (
            replace(r#"ixx="0.1" ixy="0""#, r#"ixx="-0.1" ixy="0""#),
            "link 'a': inertia tensor has a negative moment about a link axis (ixx = -0.1)",
        ),
        (
            replace(r#"<axis xyz="0 0 2"/>"#, r#"<axis xyz="0 0 0"/>"#),
            "joint 'j2': axis [0.0, 0.0, 0.0] has zero length",
        ),
        (
            replace(r#"type="continuous""#, r#"type="floating""#),
            "joint 'j2': unsupported joint type `floating`",
        ),
        (
            replace(r#"type="continuous""#, r#"type="planar""#),
            "unsupported joint type `planar`",
        ),
        (
            replace(r#"<axis xyz="0 0 2"/>"#, r#"<axis xyz="0 0 2"/><mimic joint="j9"/>"#),
            "joint 'j2': <mimic joint=\"j9\">: no joint of that name",
        ),
        (
            replace(r#"<parent link="a"/>"#, r#"<parent link="nowhere"/>"#),
            "joint 'j2': unknown link `nowhere`",
        ),
        (
            replace(r#"<child link="b"/>"#, r#"<child link="ghost"/>"#),
            "unknown link `ghost`",
        ),
        (
            replace(r#"<child link="b"/>"#, r#"<child link="a"/>"#),
            "link `a` is the child of two joints (`j1` and `j2`)",
        ),
        (
            replace(r#"<link name="b">"#, r#"<link name="a">"#),
            "duplicate name `a`",
        ),
        (replace(r#"name="j2""#, r#"name="j1""#), "duplicate name `j1`"),
        (
            replace(r#"<limit lower="-1" upper="1"/>"#, r#"<limit lower="1" upper="-1"/>"#),
            "joint limits lower 1 > upper -1",
        ),
        (
            replace(r#"<link name="base"/>"#, r#"<link name="base"/><link name="stray"/>"#),
            "several root links: 'base', 'stray'",
        ),
        (
            replace(r#"<inertial><mass value="1"/>"#, r#"<inertial>"#),
            "missing <mass> in <inertial>",
        ),
        (replace("</robot>", "<link"), "malformed XML"),
    ];
    for (urdf, expected) in cases {
        let e = urdf_err(&urdf);
        assert!(msg(&e).contains(expected), "expected `{expected}` in `{e}`");
        assert!(msg(&e).starts_with("bad.urdf"), "{e}");
    }
}

#[test]
fn cycles_are_rejected() {
    // a → b → a: no root (every link is a child).
    let urdf = r#"<robot name="c"><link name="a"/><link name="b"/>
      <joint name="x" type="continuous"><parent link="a"/><child link="b"/></joint>
      <joint name="y" type="continuous"><parent link="b"/><child link="a"/></joint></robot>"#;
    assert_eq!(urdf_err(urdf).kind, ErrorKind::NoRoot);
    // base → a plus a detached cycle b ↔ c.
    let urdf = r#"<robot name="c"><link name="base"/><link name="a"/><link name="b"/><link name="c"/>
      <joint name="x" type="continuous"><parent link="base"/><child link="a"/></joint>
      <joint name="y" type="continuous"><parent link="b"/><child link="c"/></joint>
      <joint name="z" type="continuous"><parent link="c"/><child link="b"/></joint></robot>"#;
    let e = urdf_err(urdf);
    assert!(matches!(e.kind, ErrorKind::Unreachable(_)), "{e}");
    assert!(msg(&e).contains("not connected to the root"), "{e}");
}

#[test]
fn table_errors_name_file_entry_field_and_value() {
    let good = table(&[("j1", ENTRY), ("j2", ENTRY)]);
    let m = RobotModel::from_sources(Path::new("r.urdf"), TWO_LINKS, Some((Path::new("t.toml"), &good))).unwrap();
    assert_eq!(m.transmissions.as_ref().unwrap().len(), 2);

    let bad = |field: &str, value: &str| {
        let body = ENTRY.replace(&format!("{field} = "), &format!("{field} = {value} #"));
        table(&[("j1", ENTRY), ("j2", &body)])
    };
    let cases = vec![
        (
            bad("gear_ratio", "0"),
            "t.toml:13: table entry 'j2': `gear_ratio` = 0: must be positive",
        ),
        (bad("gear_ratio", "-3"), "`gear_ratio` = -3: must be positive"),
        (
            bad("stiffness", "-1e4"),
            "table entry 'j2': `stiffness` = -10000: must be positive",
        ),
        (
            bad("link_damping", "-0.5"),
            "`link_damping` = -0.5: must not be negative",
        ),
        (
            bad("transmission_damping", "-1"),
            "`transmission_damping` = -1: must not be negative",
        ),
        (bad("motor_damping", "-1"), "`motor_damping` = -1: must not be negative"),
        (bad("rotor_inertia", "nan"), "`rotor_inertia` = NaN: must be finite"),
        (bad("friction_max", "-1"), "`friction_max` = -1: must not be negative"),
        (
            table(&[("j1", ENTRY), ("j2", ENTRY), ("j9", ENTRY)]),
            "t.toml:23: table entry 'j9': the table has an entry for joint `j9`, which is not a movable joint",
        ),
        (
            table(&[("j1", ENTRY)]),
            "t.toml: joint 'j2': movable joint `j2` has no entry in the transmission table",
        ),
        (
            table(&[("j1", ENTRY), ("j2", &format!("{ENTRY}gear = 3\n"))]),
            "malformed TOML: unknown field `gear`",
        ),
        (
            table(&[("j1", ENTRY), ("j2", &ENTRY.replace("stiffness = 1e4\n", ""))]),
            "missing field `stiffness`",
        ),
        (
            format!("gravity = [0, 0, inf]\n{good}"),
            "`gravity` = inf: must be finite",
        ),
    ];
    for (t, expected) in cases {
        let e = table_err(TWO_LINKS, &t);
        assert!(msg(&e).contains(expected), "expected `{expected}` in `{e}`");
    }
}

#[test]
fn table_gravity_overrides_default() {
    let t = format!("gravity = [0, -9.81, 0]\n{}", table(&[("j1", ENTRY), ("j2", ENTRY)]));
    let m = RobotModel::from_sources(Path::new("r.urdf"), TWO_LINKS, Some((Path::new("t.toml"), &t))).unwrap();
    assert_eq!(m.gravity, nalgebra::Vector3::new(0.0, -9.81, 0.0));
}

#[test]
fn missing_files_are_reported() {
    let e = RobotModel::load_dir(Path::new("/nonexistent/robot")).expect_err("no such folder");
    assert!(
        msg(&e).starts_with("/nonexistent/robot/robot.urdf: cannot read file"),
        "{e}"
    );
}

#[test]
fn motor_torque_limits_come_from_the_urdf_effort_or_the_table() {
    // j1 has effort 250 N m (gear 100: 2.5 N m at the motor); j2 has none.
    let urdf = TWO_LINKS.replace(
        r#"<limit lower="-1" upper="1"/>"#,
        r#"<limit lower="-1" upper="1" effort="250"/>"#,
    );
    let t = table(&[("j1", ENTRY), ("j2", ENTRY)]);
    let m = RobotModel::from_sources(Path::new("r.urdf"), &urdf, Some((Path::new("t.toml"), &t))).unwrap();
    assert_eq!(m.joints[0].effort, Some(250.0));
    assert_eq!(m.motor_torque_limits(), Some(vec![2.5, f64::INFINITY]));
    // The table's torque_max overrides the effort.
    let over = format!("{ENTRY}torque_max = 1.25\n");
    let t = table(&[("j1", &over), ("j2", &over)]);
    let m = RobotModel::from_sources(Path::new("r.urdf"), &urdf, Some((Path::new("t.toml"), &t))).unwrap();
    assert_eq!(m.motor_torque_limits(), Some(vec![1.25, 1.25]));
    // Exporters write effort="0" for "unknown": no limit.
    let zero = TWO_LINKS.replace(
        r#"<limit lower="-1" upper="1"/>"#,
        r#"<limit lower="-1" upper="1" effort="0"/>"#,
    );
    let m = RobotModel::from_sources(Path::new("r.urdf"), &zero, None).unwrap();
    assert_eq!(m.joints[0].effort, None);
    assert_eq!(m.motor_torque_limits(), None, "no table: no drive");
    // A negative effort or torque_max is an error naming the file, the item and the value.
    let neg = TWO_LINKS.replace(
        r#"<limit lower="-1" upper="1"/>"#,
        r#"<limit lower="-1" upper="1" effort="-5"/>"#,
    );
    let e = msg(&urdf_err(&neg));
    assert!(
        e.starts_with("bad.urdf:3: joint 'j1'") && e.contains("`effort` = -5: must not be negative"),
        "{e}"
    );
    let bad = format!("{ENTRY}torque_max = -1\n");
    let e = msg(&table_err(TWO_LINKS, &table(&[("j1", &bad), ("j2", ENTRY)])));
    assert!(
        e.contains("t.toml:") && e.contains("table entry 'j1'") && e.contains("`torque_max` = -1: must be positive"),
        "{e}"
    );
}
