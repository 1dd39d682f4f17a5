//! Normative joint-angle curves of healthy adults walking at self-selected
//! speed, over the gait cycle (0 = heel strike of the limb, 1 = its next
//! heel strike), in degrees and in the sign convention of the source.
//!
//! # Sources
//! Every curve keeps the figures it was reduced from
//! ([`NormativeCurve::points_deg`], one value every 5 % of the cycle):
//!
//! - sagittal hip, knee and ankle: the mean curves of Kadaba, Ramakrishnan
//!   & Wootten, *Measurement of lower extremity kinematics during level
//!   walking*, J. Orthop. Res. 8 (1990) 383-392 (40 adults, free speed,
//!   hip relative to the pelvis of the marker set), with the landmark values
//!   checked against Winter, *The Biomechanics and Motor Control of Human
//!   Gait* (2nd ed., 1991, normal cadence) and the phase-by-phase values of
//!   Perry & Burnfield, *Gait Analysis: Normal and Pathological Function*
//!   (2nd ed., 2010, ch. 4-6): knee 5° at heel strike, 18-20° loading
//!   response peak at 12-15 %, about 5° in terminal stance, 35-40° at toe off
//!   (60 %), 60-62° peak at 72-73 %; hip 30° at heel strike, -9..-10° at
//!   52-55 %, 32-33° peak at 85-90 %; ankle 0° at heel strike, -5..-6° at
//!   5-8 %, +10..+11° at 45-48 %, -17° at 62-65 %.
//! - hip ab/adduction, hip rotation and pelvic tilt, obliquity and rotation:
//!   the mean curves of Kadaba et al. (1990); their amplitudes (hip
//!   adduction peak 7-8° in loading response, abduction 7° in initial swing,
//!   hip rotation within ±6°, pelvic obliquity ±4°, rotation ±4°, tilt ±1°
//!   about its mean) are typical of the normative literature.
//!
//! The points are a typed-in reading of those published mean curves: the
//! landmark values above with the points between them following the
//! published shapes. They are not a digitisation, so they agree with the
//! original curves to roughly ±2°, well inside the between-subject standard
//! deviation (4-6° sagittal). The pelvic curves are given for the first half
//! cycle and completed by the left-right symmetry of walking (tilt repeats
//! every half cycle; obliquity and rotation change sign).
//!
//! # Reduction
//! Each curve is the truncated Fourier series of its 20 points,
//! `f(φ) = a0 + Σ_{n=1..6} a_n cos(2πnφ) + b_n sin(2πnφ)`, the coefficients
//! being the discrete Fourier transform of the points (20 points determine
//! harmonics 0-10; 7-10 are dropped). The largest
//! deviation of the series from its points is stored with each curve
//! ([`NormativeCurve::max_error_deg`]); the tests recompute both.

use core::f64::consts::TAU;

/// Number of harmonics kept per curve.
pub const HARMONICS: usize = 6;

/// Number of typed-in points per curve (every 5 % of the cycle, 0 to 95 %).
pub const POINTS: usize = 20;

/// A truncated Fourier series over the gait cycle (degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fourier {
    /// Mean `a0`.
    pub mean: f64,
    /// Cosine coefficients `a_1 .. a_6`.
    pub cos: [f64; HARMONICS],
    /// Sine coefficients `b_1 .. b_6`.
    pub sin: [f64; HARMONICS],
}

impl Fourier {
    /// Value (degrees) at gait phase `phase` (any real; period 1).
    pub fn eval(&self, phase: f64) -> f64 {
        let mut v = self.mean;
        for n in 0..HARMONICS {
            let w = TAU * (n + 1) as f64 * phase;
            v += self.cos[n] * w.cos() + self.sin[n] * w.sin();
        }
        v
    }

    /// Derivative (degrees per unit phase) at `phase`.
    pub fn derivative(&self, phase: f64) -> f64 {
        let mut v = 0.0;
        for n in 0..HARMONICS {
            let k = TAU * (n + 1) as f64;
            let w = k * phase;
            v += k * (self.sin[n] * w.cos() - self.cos[n] * w.sin());
        }
        v
    }

    /// The discrete Fourier transform of `POINTS` equally spaced samples
    /// (phase `i / POINTS`), truncated to [`HARMONICS`] harmonics.
    pub fn from_points(points: &[f64; POINTS]) -> Fourier {
        let n = POINTS as f64;
        let mean = points.iter().sum::<f64>() / n;
        let mut cos = [0.0; HARMONICS];
        let mut sin = [0.0; HARMONICS];
        for h in 0..HARMONICS {
            for (i, p) in points.iter().enumerate() {
                let w = TAU * (h + 1) as f64 * i as f64 / n;
                cos[h] += 2.0 * p * w.cos() / n;
                sin[h] += 2.0 * p * w.sin() / n;
            }
        }
        Fourier { mean, cos, sin }
    }
}

/// One normative curve: its source figures and their Fourier reduction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormativeCurve {
    /// What it is, with its sign convention.
    pub name: &'static str,
    /// Where the figures come from.
    pub source: &'static str,
    /// The typed-in figures (degrees) at 0, 5, ..., 95 % of the cycle.
    pub points_deg: [f64; POINTS],
    /// The reduction (degrees).
    pub fourier: Fourier,
    /// Largest |series - point| over the 20 points (degrees), rounded up.
    pub max_error_deg: f64,
}

const KADABA: &str = "Kadaba, Ramakrishnan & Wootten 1990 (J. Orthop. Res. 8:383), mean curves";
const KADABA_WINTER_PERRY: &str = "Kadaba et al. 1990 mean curves; landmarks checked against \
     Winter 1991 (normal cadence) and Perry & Burnfield 2010";

/// Knee flexion (+), 0 in anatomical standing.
pub const KNEE_FLEXION: NormativeCurve = NormativeCurve {
    name: "knee flexion (+)",
    source: KADABA_WINTER_PERRY,
    points_deg: [
        5.0, 12.0, 17.5, 19.0, 17.0, 13.5, 10.0, 7.0, 5.5, 6.5, 10.5, 20.0, 36.0, 51.0, 60.0, 61.0,
        53.0, 39.0, 23.0, 10.0,
    ],
    fourier: Fourier {
        mean: 23.825,
        cos: [-1.0589, -14.3532, -0.7836, -1.1936, -0.45, -0.3218],
        sin: [-20.5782, 6.3941, 3.4731, 0.2014, 0.5, -0.0745],
    },
    max_error_deg: 0.7,
};

/// Hip flexion (+), thigh relative to the pelvis of the marker set (whose
/// standing anterior tilt makes standing read about +10°; see
/// [`HIP_FLEXION_STANDING_OFFSET_DEG`]).
pub const HIP_FLEXION: NormativeCurve = NormativeCurve {
    name: "hip flexion (+), marker-set pelvis",
    source: KADABA_WINTER_PERRY,
    points_deg: [
        30.0, 29.0, 26.5, 23.0, 18.5, 14.0, 9.5, 5.0, 1.0, -3.0, -8.0, -9.0, -4.5, 4.0, 13.0, 21.0,
        27.0, 31.0, 32.5, 31.5,
    ],
    fourier: Fourier {
        mean: 14.6,
        cos: [19.1073, -3.1093, -0.0104, -0.2868, -0.15, -0.0907],
        sin: [-2.3288, -2.7432, 1.4246, -0.4798, 0.35, -0.079],
    },
    max_error_deg: 0.3,
};

/// What [`HIP_FLEXION`] reads in anatomical standing (degrees): the mean
/// anterior tilt of the marker-set pelvis (about 10-12° in Kadaba et al.
/// 1990). It is subtracted to bring the curve to the anatomical zero of
/// [`walkmimic_core::human`] (thigh aligned with the pelvis when standing).
pub const HIP_FLEXION_STANDING_OFFSET_DEG: f64 = 10.0;

/// Ankle dorsiflexion (+), 0 in anatomical standing.
pub const ANKLE_DORSIFLEXION: NormativeCurve = NormativeCurve {
    name: "ankle dorsiflexion (+)",
    source: KADABA_WINTER_PERRY,
    points_deg: [
        0.0, -5.0, -4.0, 0.0, 3.5, 5.5, 7.0, 8.0, 9.5, 10.5, 9.5, 1.0, -12.0, -17.0, -13.0, -6.5,
        -2.5, -0.5, 0.5, 0.5,
    ],
    fourier: Fourier {
        mean: -0.25,
        cos: [-1.8367, 2.129, -3.2343, 2.1658, -0.15, 0.396],
        sin: [6.8586, -6.5074, 0.0002, -0.1833, -0.95, 0.2103],
    },
    max_error_deg: 0.8,
};

/// Hip adduction (+): the source's convention; abduction is its negative.
pub const HIP_ADDUCTION: NormativeCurve = NormativeCurve {
    name: "hip adduction (+)",
    source: KADABA,
    points_deg: [
        1.0, 4.0, 6.5, 7.5, 7.5, 7.0, 6.0, 5.0, 4.0, 3.0, 1.5, -1.0, -4.0, -6.5, -7.0, -5.5, -3.5,
        -1.5, 0.0, 0.5,
    ],
    fourier: Fourier {
        mean: 1.225,
        cos: [1.309, 0.445, -1.2217, -0.1964, -0.2, -0.17],
        sin: [6.2751, -0.5274, -0.0414, 0.2014, -0.05, -0.0027],
    },
    max_error_deg: 0.2,
};

/// Hip internal rotation (+).
pub const HIP_INTERNAL_ROTATION: NormativeCurve = NormativeCurve {
    name: "hip internal rotation (+)",
    source: KADABA,
    points_deg: [
        1.0, 2.5, 3.5, 4.0, 3.5, 3.0, 2.0, 1.0, 0.0, -1.0, -2.0, -3.5, -5.0, -6.0, -5.5, -4.0,
        -2.0, 0.0, 1.0, 1.5,
    ],
    fourier: Fourier {
        mean: -0.3,
        cos: [2.5605, 0.1368, -0.7544, -0.1559, -0.15, -0.0868],
        sin: [3.3753, -0.7288, -0.1278, 0.0769, -0.05, -0.0096],
    },
    max_error_deg: 0.3,
};

/// Pelvic tilt, anterior (+), about its mean (shared by both sides).
pub const PELVIC_TILT: NormativeCurve = NormativeCurve {
    name: "pelvic tilt, anterior (+), mean removed",
    source: KADABA,
    points_deg: [
        0.6, -0.3, -1.0, -1.2, -1.0, -0.5, 0.2, 0.8, 1.1, 1.0, 0.6, -0.3, -1.0, -1.2, -1.0, -0.5,
        0.2, 0.8, 1.1, 1.0,
    ],
    fourier: Fourier {
        mean: -0.03,
        cos: [0.0, 0.4936, 0.0, 0.0624, 0.0, 0.0464],
        sin: [0.0, -1.0738, 0.0, -0.0308, 0.0, 0.0065],
    },
    max_error_deg: 0.1,
};

/// Pelvic obliquity, up on the side of the limb whose cycle it is (+).
pub const PELVIC_OBLIQUITY: NormativeCurve = NormativeCurve {
    name: "pelvic obliquity, up on the reference side (+)",
    source: KADABA,
    points_deg: [
        0.5, 2.5, 3.8, 4.2, 3.8, 2.7, 1.2, 0.4, -0.1, -0.4, -0.5, -2.5, -3.8, -4.2, -3.8, -2.7,
        -1.2, -0.4, 0.1, 0.4,
    ],
    fourier: Fourier {
        mean: 0.0,
        cos: [1.8901, 0.0, -0.9436, 0.0, -0.16, 0.0],
        sin: [2.8001, 0.0, 0.2001, 0.0, 0.04, 0.0],
    },
    max_error_deg: 0.3,
};

/// Pelvic rotation, reference side forward (+).
pub const PELVIC_ROTATION: NormativeCurve = NormativeCurve {
    name: "pelvic rotation, reference side forward (+)",
    source: KADABA,
    points_deg: [
        4.0, 4.0, 3.6, 3.0, 2.2, 1.2, 0.2, -1.0, -2.2, -3.3, -4.0, -4.0, -3.6, -3.0, -2.2, -1.2,
        -0.2, 1.0, 2.2, 3.3,
    ],
    fourier: Fourier {
        mean: 0.0,
        cos: [3.7208, 0.0, 0.2153, 0.0, 0.04, 0.0],
        sin: [1.228, 0.0, -0.019, 0.0, -0.02, 0.0],
    },
    max_error_deg: 0.1,
};

/// Every curve, for reports and tests.
pub const ALL: [&NormativeCurve; 8] = [
    &HIP_FLEXION,
    &KNEE_FLEXION,
    &ANKLE_DORSIFLEXION,
    &HIP_ADDUCTION,
    &HIP_INTERNAL_ROTATION,
    &PELVIC_TILT,
    &PELVIC_OBLIQUITY,
    &PELVIC_ROTATION,
];
