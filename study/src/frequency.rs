//! Frequency-domain data of the study's figures: Bode of G and of each decoupled system at
//! q₀ (figures 5.9–5.23), RGA and Gershgorin ratios vs frequency, and G along the LPV
//! trajectory (figures 5.28–5.32).

use crate::StudyError;
use crate::loops::Designs;
use crate::systems::{System, Transfers};
use flexjoint_runtime::decouple::{Decoupler, DesignError, Kind, Variant};
use flexjoint_runtime::lti::{C64, Output};
use flexjoint_runtime::metrics::{gershgorin, log_grid, rga, rga_number};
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
    /// The RGA-number ‖Λ − I‖_sum of each system's matrix (twice the thesis's (5.29)).
    pub rga_number: Vec<(System, Vec<f64>)>,
    /// G D of the four simplified variants (docs/decouplers.md; V1 is the study's), or why a
    /// variant cannot be realized on this robot.
    pub variants: Vec<(Variant, Result<Vec<Mat2>, DesignError>)>,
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
    let mut numbers = Vec::new();
    for system in System::ALL {
        let d = designs.get(Output::Q, system);
        let h: Vec<Mat2> = omegas
            .iter()
            .map(|&w| d.decoupler.decoupled(&g, C64::new(0.0, w)))
            .collect();
        let mut r = Vec::with_capacity(h.len());
        let mut z = Vec::with_capacity(h.len());
        let mut k = Vec::with_capacity(h.len());
        for m in &h {
            let l = rga(&dm(m)).unwrap_or_else(|_| DMatrix::from_element(2, 2, C64::new(f64::NAN, 0.0)));
            r.push([l[(0, 0)].norm(), l[(0, 1)].norm()]);
            k.push(rga_number(&l));
            let (_, ratio) = gershgorin(&dm(m));
            z.push([ratio[0], ratio[1]]);
        }
        systems.push((system, h));
        rgas.push((system, r));
        gers.push((system, z));
        numbers.push((system, k));
    }
    let variants = [Variant::V1, Variant::V2, Variant::V3, Variant::V4]
        .into_iter()
        .map(|v| {
            let d = Decoupler::design(Kind::Simplified(v), &g);
            (
                v,
                d.map(|d| omegas.iter().map(|&w| d.decoupled(&g, C64::new(0.0, w))).collect()),
            )
        })
        .collect();
    Ok(FrequencyData {
        omegas,
        systems,
        rga: rgas,
        gershgorin: gers,
        rga_number: numbers,
        variants,
    })
}

/// G_q and G_q D_LPV(q) at configurations along a trajectory (figures 5.28–5.32).
#[derive(Debug, Clone, PartialEq)]
pub struct LpvFrequency {
    pub omegas: Vec<f64>,
    pub configurations: Vec<[f64; 2]>,
    pub g: Vec<Vec<Mat2>>,
    /// For each decoupled system, the matrix its loops see with the decoupler re-designed at
    /// each configuration (U(q)ᵀ G V(q) for SVD).
    pub systems: Vec<(System, Vec<Vec<Mat2>>)>,
}

pub fn along(
    transfers: &Transfers,
    configurations: &[[f64; 2]],
    static_omega: f64,
    svd_omega: f64,
) -> Result<LpvFrequency, StudyError> {
    let omegas = log_grid(1e-1, 1e4, 161)?;
    let mut g = Vec::new();
    let mut systems: Vec<(System, Vec<Vec<Mat2>>)> = System::ALL
        .into_iter()
        .filter(|s| *s != System::Original)
        .map(|s| (s, Vec::new()))
        .collect();
    for q in configurations {
        let tf = transfers.of(Output::Q, q);
        g.push(omegas.iter().map(|&w| tf.eval(C64::new(0.0, w))).collect());
        for (system, along) in systems.iter_mut() {
            let Some(kind) = system.kind(static_omega, svd_omega) else {
                continue;
            };
            // Not realizable here (its LPV runs are listed as not run): left out of the figure.
            if let Ok(d) = Decoupler::design(kind, &tf) {
                along.push(omegas.iter().map(|&w| d.decoupled(&tf, C64::new(0.0, w))).collect());
            }
        }
    }
    systems.retain(|(_, along)| along.len() == configurations.len());
    Ok(LpvFrequency {
        omegas,
        configurations: configurations.to_vec(),
        g,
        systems,
    })
}

/// One entry of a 2×2 frequency response as a Bode plot draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeEntry {
    /// 20 log₁₀|g| [dB] at each frequency (|g| floored at 1e-300).
    pub magnitude_db: Vec<f64>,
    /// arg g [deg], unwrapped along the grid.
    pub phase_deg: Vec<f64>,
    /// Cancelled to round-off: every |g| under 1e-9 of the response's largest entry, so
    /// neither its magnitude nor its phase is worth drawing.
    pub cancelled: bool,
}

/// The Bode data of a 2×2 response over its grid, `[i][j]`.
pub fn bode(m: &[Mat2]) -> [[BodeEntry; 2]; 2] {
    let largest = m
        .iter()
        .flat_map(|g| g.iter().flatten())
        .map(|c| c.norm())
        .fold(0.0, f64::max);
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let e: Vec<C64> = m.iter().map(|g| g[i][j]).collect();
            BodeEntry {
                magnitude_db: e.iter().map(|c| 20.0 * c.norm().max(1e-300).log10()).collect(),
                phase_deg: flexjoint_runtime::lti::unwrap_degrees(e.iter().map(|c| c.arg().to_degrees())),
                cancelled: e.iter().all(|c| c.norm() <= 1e-9 * largest),
            }
        })
    })
}
