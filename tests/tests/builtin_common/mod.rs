//! Measurements on generated walks, from the samples alone.
#![allow(dead_code)]

use walkmimic::recording::Recording;
use walkmimic_core::human::{HumanSample, Segment, rot};
use walkmimic_core::model::Side;

/// A stretch of samples over which one foot rests flat (ankle and ball of
/// the foot both still).
#[derive(Clone, Debug)]
pub struct Rest {
    pub side: Side,
    /// First and last sample index.
    pub first: usize,
    pub last: usize,
    /// Mean ankle position over the stretch.
    pub ankle: [f64; 3],
    /// Largest distance (m) of ankle or ball from where they were at the
    /// first sample.
    pub slip: f64,
    /// Foot yaw (rad) at the first sample.
    pub yaw: f64,
}

pub fn speed(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

pub fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    speed([a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

/// Yaw (rad) of a segment's x axis.
pub fn yaw_of(s: &HumanSample, seg: Segment) -> f64 {
    let m = rot::quat_to_mat(s.segment(seg).orientation);
    m[1][0].atan2(m[0][0])
}

/// Stretches where a foot's ankle and ball move slower than `threshold`
/// (m/s) for at least `min_len` samples, in order of their first sample.
pub fn rests(rec: &Recording, threshold: f64, min_len: usize) -> Vec<Rest> {
    let mut out = Vec::new();
    for side in Side::BOTH {
        let i = side.index();
        let still: Vec<bool> = rec
            .samples
            .iter()
            .map(|s| speed(s.feet[i].velocity) < threshold && speed(s.toes[i].velocity) < threshold)
            .collect();
        let mut k = 0;
        while k < still.len() {
            if !still[k] {
                k += 1;
                continue;
            }
            let first = k;
            while k < still.len() && still[k] {
                k += 1;
            }
            let last = k - 1;
            if last + 1 - first >= min_len {
                let s0 = &rec.samples[first];
                let mut ankle = [0.0; 3];
                let mut slip: f64 = 0.0;
                for s in &rec.samples[first..=last] {
                    for (a, p) in ankle.iter_mut().zip(s.feet[i].position) {
                        *a += p / (last + 1 - first) as f64;
                    }
                    slip = slip
                        .max(dist(s.feet[i].position, s0.feet[i].position))
                        .max(dist(s.toes[i].position, s0.toes[i].position));
                }
                out.push(Rest {
                    side,
                    first,
                    last,
                    ankle,
                    slip,
                    yaw: yaw_of(s0, Segment::foot(side)),
                });
            }
        }
    }
    out.sort_by_key(|r| (r.first, r.side.index()));
    out
}

/// Heel strikes measured from the samples: the first sample of each
/// stretch (after the start) in which the heel point of a foot stays
/// still while the ankle still moves (the heel rocker), per side, with its
/// time.
pub fn heel_strikes(rec: &Recording, heel: [f64; 3], threshold: f64) -> Vec<(f64, Side)> {
    let mut out = Vec::new();
    for side in Side::BOTH {
        let i = side.index();
        let heel_pos: Vec<[f64; 3]> = rec
            .samples
            .iter()
            .map(|s| {
                let m = rot::quat_to_mat(s.segment(Segment::foot(side)).orientation);
                let p = s.feet[i].position;
                [0, 1, 2].map(|r| p[r] + m[r][0] * heel[0] + m[r][1] * heel[1] + m[r][2] * heel[2])
            })
            .collect();
        let dt = 1.0 / rec.rate_hz;
        // A strike: the heel comes to rest on the floor after having been
        // in the air (higher than 2 cm).
        let mut airborne = false;
        for k in 1..heel_pos.len() {
            let v = dist(heel_pos[k], heel_pos[k - 1]) / dt;
            let still = v < threshold && heel_pos[k][2] < 0.01;
            if still && airborne {
                out.push((rec.samples[k - 1].time, side));
                airborne = false;
            }
            if heel_pos[k][2] > 0.02 {
                airborne = true;
            }
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Linear interpolation of `f` over the samples at time `t`.
pub fn at(rec: &Recording, t: f64, f: impl Fn(&HumanSample) -> f64) -> f64 {
    let x = t * rec.rate_hz;
    let k = (x.floor() as usize).min(rec.samples.len() - 2);
    let u = x - k as f64;
    (1.0 - u) * f(&rec.samples[k]) + u * f(&rec.samples[k + 1])
}
