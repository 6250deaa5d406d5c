//! What an FMU carries besides the library: `modelDescription.xml` (FMI 2.0, co-simulation)
//! and `resources/flexjoint-fmu.toml`, the settings the library reads at instantiation.

use crate::variables::{Role, Variable, variables};
use flexjoint_model::RobotModel;
use flexjoint_runtime::plant::Model;
use std::fmt::Write;

/// The settings file in the FMU's `resources/` (beside `robot.urdf` and `transmissions.toml`).
pub const CONFIG_FILE: &str = "flexjoint-fmu.toml";

pub use flexjoint_model::xml_limits::{MAX_TABLE_BYTES, MAX_URDF_BYTES};

/// The largest settings file the library reads [bytes].
pub const MAX_CONFIG_BYTES: u64 = 64 << 10;

/// The FMU's settings: what `flexjoint fmu` chose, which the library must not guess.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The model description's GUID; `fmi2Instantiate` refuses another.
    pub guid: String,
    /// The plant model (`--plant`, as [`Model::as_str`] names it).
    pub plant: String,
    /// The default of the `step_size` parameter [s].
    pub step_size: f64,
    /// The robot's name (the description's folder name when exported), for messages.
    pub robot: String,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("{file}: {message}")]
    Toml { file: String, message: String },
    #[error(
        "{file}: plant '{plant}': not a plant model (one of rigid, elastic, relative-damped, direct-damped, industrial)"
    )]
    Plant { file: String, plant: String },
    #[error("{file}: step_size {value}: must be positive and finite")]
    StepSize { file: String, value: f64 },
}

impl Config {
    /// Parses and checks the settings; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<(Config, Model), ConfigError> {
        let c: Config = toml::from_str(text).map_err(|e| ConfigError::Toml {
            file: file.into(),
            message: e.message().to_string(),
        })?;
        let model = Model::from_name(&c.plant).ok_or_else(|| ConfigError::Plant {
            file: file.into(),
            plant: c.plant.clone(),
        })?;
        if !(c.step_size > 0.0 && c.step_size.is_finite()) {
            return Err(ConfigError::StepSize {
                file: file.into(),
                value: c.step_size,
            });
        }
        Ok((c, model))
    }

    pub fn to_toml(&self) -> String {
        format!(
            "# Written by `flexjoint fmu`: the settings the FMU's library reads (docs/fmu.md).\nguid = {}\nplant = {}\nstep_size = {:e}\nrobot = {}\n",
            toml_string(&self.guid),
            toml_string(&self.plant),
            self.step_size,
            toml_string(&self.robot)
        )
    }
}

/// `text` as a TOML basic string.
fn toml_string(text: &str) -> String {
    toml::Value::String(text.into()).to_string()
}

/// `text` escaped for an XML attribute value.
pub fn xml_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Tabs and line breaks in an attribute would be normalized to spaces anyway; other
            // control characters are not XML.
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// The units the variables use, as FMI base-unit exponents (kg, m, s, rad).
const UNITS: [(&str, [i32; 4]); 13] = [
    ("s", [0, 0, 1, 0]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("m", [0, 1, 0, 0]),
    ("m/s", [0, 1, -1, 0]),
    ("N", [1, 1, -2, 0]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N/m", [1, 0, -2, 0]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("N.s/m", [1, 0, -1, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("1", [0, 0, 0, 0]),
];

/// `modelDescription.xml` of the FMU of `model` with `plant` (FMI 2.0 co-simulation).
pub fn model_description(
    model: &RobotModel,
    plant: Model,
    model_identifier: &str,
    config: &Config,
    tool: &str,
) -> String {
    let vars = variables(model, plant, config.step_size);
    let mut x = String::new();
    let e = xml_escape;
    // `write!` into a String cannot fail.
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="{}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        e(&model.name),
        e(&config.guid),
        e(&format!(
            "{} plant of robot '{}' ({} joints), link-side torques in, link and motor states out",
            plant.as_str(),
            model.name,
            model.dof()
        )),
        e(tool)
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        e(model_identifier)
    );
    let used: Vec<&str> = UNITS
        .iter()
        .map(|(u, _)| *u)
        .filter(|u| vars.iter().any(|v| v.unit == *u))
        .collect();
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, [kg, m, s, rad]) in UNITS.iter().filter(|(u, _)| used.contains(u)) {
        let mut base = String::new();
        for (k, p) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
            if *p != 0 {
                let _ = write!(base, r#" {k}="{p}""#);
            }
        }
        let _ = writeln!(x, r#"    <Unit name="{name}"><BaseUnit{base}/></Unit>"#);
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>"#
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (index, v) in vars.iter().enumerate() {
        let _ = writeln!(x, "    <!-- index {} -->", index + 1);
        let _ = writeln!(x, "{}", scalar_variable(v));
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let outputs: Vec<usize> = (vars.iter().enumerate())
        .filter(|(_, v)| matches!(v.role, Role::Output(_)))
        .map(|(i, _)| i + 1)
        .collect();
    let _ = writeln!(x, "  <ModelStructure>");
    let _ = writeln!(x, "    <Outputs>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

fn scalar_variable(v: &Variable) -> String {
    let start = match v.role {
        Role::Output(_) => String::new(),
        // Shortest round-trip form: the importer reads back the table's value exactly.
        _ => format!(r#" start="{:?}""#, v.start),
    };
    let initial = match v.role {
        Role::Output(_) => r#" initial="calculated""#,
        Role::Torque => "",
        _ => r#" initial="exact""#,
    };
    format!(
        r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{}"{initial}>
      <Real unit="{}"{start}/>
    </ScalarVariable>"#,
        xml_escape(&v.name),
        v.vr,
        xml_escape(&v.description),
        v.causality(),
        v.variability(),
        v.unit,
    )
}
