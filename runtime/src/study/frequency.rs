//! Frequency-domain data of the study's figures: Bode of G and of each decoupled system at
//! q₀ (figures 5.9–5.23), RGA and Gershgorin ratios vs frequency, and G along the LPV
//! trajectory (figures 5.28–5.32).

use super::StudyError;
use super::loops::Designs;
use super::systems::{System, Transfers};
use crate::decouple::{Decoupler, Kind};
use crate::lti::{C64, Output};
use crate::metrics::{gershgorin, log_grid, rga};
use nalgebra::DMatrix;

pub type Mat2 = [[C64; 2]; 2];

/// Frequency responses at q₀ = 0 (output q).
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyData {
    pub omegas: Vec<f64>,
    /// G(jω), and for each system the matrix its controller sees (G D; Uᵀ G V for SVD).
    pub systems: Vec<(System, Vec<Mat2>)>,
    /// |λ₁₁| and |λ₁₂| of the RGA of each system's matrix.
    pub rga: Vec<(System, Vec<[f64; 2]>)>,
    /// Gershgorin ratios ζ₁, ζ₂ of each system's matrix.
    pub gershgorin: Vec<(System, Vec<[f64; 2]>)>,
}

fn dm(g: &Mat2) -> DMatrix<C64> {
    DMatrix::from_fn(2, 2, |i, j| g[i][j])
}

pub fn at_rest(transfers: &Transfers, designs: &Designs) -> Result<FrequencyData, StudyError> {
    let omegas = log_grid(1e-1, 1e4, 241)?;
    let g = transfers.of(Output::Q, &[0.0, 0.0]);
    let mut systems = Vec::new();
    let mut rgas = Vec::new();
    let mut gers = Vec::new();
    for system in System::ALL {
        let d = designs.get(Output::Q, system);
        let h: Vec<Mat2> = omegas
            .iter()
            .map(|&w| d.decoupler.decoupled(&g, C64::new(0.0, w)))
            .collect();
        let mut r = Vec::with_capacity(h.len());
        let mut z = Vec::with_capacity(h.len());
        for m in &h {
            let l = rga(&dm(m)).unwrap_or_else(|_| DMatrix::from_element(2, 2, C64::new(f64::NAN, 0.0)));
            r.push([l[(0, 0)].norm(), l[(0, 1)].norm()]);
            let (_, ratio) = gershgorin(&dm(m));
            z.push([ratio[0], ratio[1]]);
        }
        systems.push((system, h));
        rgas.push((system, r));
        gers.push((system, z));
    }
    Ok(FrequencyData {
        omegas,
        systems,
        rga: rgas,
        gershgorin: gers,
    })
}

/// G_q and G_q D_LPV(q) at configurations along a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct LpvFrequency {
    pub omegas: Vec<f64>,
    pub configurations: Vec<[f64; 2]>,
    pub g: Vec<Vec<Mat2>>,
    /// With the simplified decoupler re-designed at each configuration.
    pub simplified: Vec<Vec<Mat2>>,
}

pub fn along(transfers: &Transfers, configurations: &[[f64; 2]]) -> Result<LpvFrequency, StudyError> {
    let omegas = log_grid(1e-1, 1e4, 161)?;
    let mut g = Vec::new();
    let mut simplified = Vec::new();
    for q in configurations {
        let tf = transfers.of(Output::Q, q);
        let kind = Kind::Simplified(crate::decouple::Variant::V1);
        let d = Decoupler::design(kind, &tf).map_err(|source| StudyError::LpvDecoupler { kind, q: *q, source })?;
        g.push(omegas.iter().map(|&w| tf.eval(C64::new(0.0, w))).collect());
        simplified.push(omegas.iter().map(|&w| d.decoupled(&tf, C64::new(0.0, w))).collect());
    }
    Ok(LpvFrequency {
        omegas,
        configurations: configurations.to_vec(),
        g,
        simplified,
    })
}
