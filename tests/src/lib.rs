//! Helpers shared by the workspace-level tests.

/// A small deterministic generator (SplitMix64): tests need reproducible random states.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn array<const N: usize>(&mut self, lo: f64, hi: f64) -> [f64; N] {
        std::array::from_fn(|_| self.uniform(lo, hi))
    }
}

/// max |a − b| / max |b| (or max |a| when b is zero).
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let diff = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let scale = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    if scale == 0.0 { diff } else { diff / scale }
}

pub fn flat<const N: usize>(m: &[[f64; N]; N]) -> Vec<f64> {
    m.iter().flatten().copied().collect()
}

/// A six-joint arm the tests write themselves (alternating vertical and horizontal axes,
/// offset and tilted links, full inertia tensors): its URDF and its transmission table.
pub fn six_joint_arm() -> (String, String) {
    let mut urdf = String::from("<?xml version=\"1.0\"?>\n<robot name=\"six\">\n  <link name=\"l0\"/>\n");
    let mut table = String::new();
    for j in 1..=6 {
        let axis = if j % 2 == 1 { "0 0 1" } else { "0 1 0" };
        let (m, len) = (8.0 / j as f64, 0.5 - 0.06 * j as f64);
        urdf += &format!(
            "  <joint name=\"j{j}\" type=\"revolute\">\n    <parent link=\"l{p}\"/><child link=\"l{j}\"/>\n    \
             <origin xyz=\"{x} 0.03 {z}\" rpy=\"0.1 0 0.2\"/><axis xyz=\"{axis}\"/>\n    \
             <limit lower=\"-3\" upper=\"3\" effort=\"{e}\" velocity=\"3\"/>\n  </joint>\n  \
             <link name=\"l{j}\">\n    <inertial>\n      <origin xyz=\"{c} 0.01 0.02\" rpy=\"0 0 0\"/>\n      \
             <mass value=\"{m}\"/>\n      <inertia ixx=\"{i1}\" ixy=\"0.001\" ixz=\"-0.002\" iyy=\"{i2}\" iyz=\"0.0015\" izz=\"{i3}\"/>\n    \
             </inertial>\n  </link>\n",
            p = j - 1,
            x = if j == 1 { 0.0 } else { len },
            z = if j == 1 { 0.3 } else { 0.05 },
            e = 300.0 / j as f64,
            c = len / 2.0,
            i1 = 0.02 * m,
            i2 = 0.03 * m,
            i3 = 0.025 * m,
        );
        table += &format!(
            "[joints.j{j}]\ngear_ratio = {r}\nrotor_inertia = {b:e}\nstiffness = {k:e}\ntransmission_damping = {d}\n\
             link_damping = 1.5\nmotor_damping = 1.0e-03\ntorque_constant = 0.1\nfriction_max = 0.05\nfriction_speed = 20.0\n\n",
            r = 100.0 + 10.0 * j as f64,
            b = 2.0e-4 / j as f64,
            k = 6.0e4 / j as f64,
            d = 30.0 / j as f64,
        );
    }
    urdf += "</robot>\n";
    (urdf, table)
}

/// Writes [`six_joint_arm`] as `robot.urdf` and `transmissions.toml` into `dir` (a test's
/// temporary folder).
pub fn write_six_joint_arm(dir: &std::path::Path) {
    let (urdf, table) = six_joint_arm();
    std::fs::write(dir.join("robot.urdf"), urdf).expect("the test's temporary folder is writable");
    std::fs::write(dir.join("transmissions.toml"), table).expect("the test's temporary folder is writable");
}
