//! Segment lengths and masses of the built-in human from body height.
//!
//! Lengths are fractions of the height `H` from the segment-length figure
//! of Winter, *Biomechanics and Motor Control of Human Movement* (4th ed.
//! 2009, Fig. 4.1, after Drillis & Contini 1966): hip joint (greater
//! trochanter) 0.530 H, knee 0.285 H, ankle 0.039 H above the floor,
//! shoulder 0.818 H, chin 0.870 H; foot length 0.152 H; upper arm
//! 0.186 H, forearm 0.146 H. The hip joint centres are 0.10 H apart: Bell
//! et al. (J. Biomech. 23, 1990) put each 36 % of the inter-ASIS width from
//! the midline, and the inter-ASIS width is about 0.14 H. Along the foot
//! (from the ankle, fractions of its length): heel -0.22, ball (metatarsal
//! heads) +0.50, toe tip +0.78, the metatarsophalangeal joint 0.08 above
//! the sole. Segment masses and centre-of-mass positions are Dempster's as
//! tabulated by Winter (2009, Table 4.1).

/// Body dimensions (metres) of the built-in human.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Standing height.
    pub height: f64,
    /// Hip joint centre to knee.
    pub thigh: f64,
    /// Knee to ankle joint centre.
    pub shank: f64,
    /// Ankle joint centre above the sole.
    pub ankle_height: f64,
    /// Distance between the two hip joint centres.
    pub hip_separation: f64,
    /// Foot length, heel to toe tip.
    pub foot_length: f64,
    /// Heel (sole contact) ahead of the ankle (negative: behind).
    pub heel_x: f64,
    /// Ball of the foot (metatarsophalangeal joint) ahead of the ankle.
    pub ball_x: f64,
    /// Toe tip ahead of the ankle.
    pub toe_tip_x: f64,
    /// Metatarsophalangeal joint centre above the sole.
    pub mtp_height: f64,
    /// Upper arm (shoulder joint to elbow).
    pub upper_arm: f64,
    /// Forearm (elbow to wrist).
    pub forearm: f64,
}

impl Body {
    /// Dimensions of a person of standing height `height` (m).
    pub fn from_height(height: f64) -> Body {
        let h = height;
        let foot = 0.152 * h;
        Body {
            height: h,
            thigh: (0.530 - 0.285) * h,
            shank: (0.285 - 0.039) * h,
            ankle_height: 0.039 * h,
            hip_separation: 0.10 * h,
            foot_length: foot,
            heel_x: -0.22 * foot,
            ball_x: 0.50 * foot,
            toe_tip_x: 0.78 * foot,
            mtp_height: 0.08 * foot,
            upper_arm: 0.186 * h,
            forearm: 0.146 * h,
        }
    }

    /// Hip joint centre above the floor in anatomical standing.
    pub fn hip_height(&self) -> f64 {
        self.ankle_height + self.shank + self.thigh
    }

    /// Hip-to-ankle distance at knee flexion `knee` (rad).
    pub fn leg_length(&self, knee: f64) -> f64 {
        let (a, b) = (self.thigh, self.shank);
        (a * a + b * b + 2.0 * a * b * knee.cos()).sqrt()
    }

    /// Heel contact point in the foot frame (origin at the ankle).
    pub fn heel_point(&self) -> [f64; 3] {
        [self.heel_x, 0.0, -self.ankle_height]
    }

    /// Metatarsophalangeal joint centre (origin of the toe segment) in the
    /// foot frame.
    pub fn ball_point(&self) -> [f64; 3] {
        [self.ball_x, 0.0, self.mtp_height - self.ankle_height]
    }

    /// Sole point under the ball of the foot, in the foot frame.
    pub fn ball_sole_point(&self) -> [f64; 3] {
        [self.ball_x, 0.0, -self.ankle_height]
    }

    /// Toe tip (sole level) in the toe frame (origin at the
    /// metatarsophalangeal joint).
    pub fn toe_tip_in_toe(&self) -> [f64; 3] {
        [self.toe_tip_x - self.ball_x, 0.0, -self.mtp_height]
    }
}

/// Segment mass fractions of body mass (Dempster via Winter 2009).
pub(crate) mod mass {
    /// Hand.
    pub const HAND: f64 = 0.006;
    /// Forearm.
    pub const FOREARM: f64 = 0.016;
    /// Upper arm.
    pub const UPPER_ARM: f64 = 0.028;
    /// Foot (toes included).
    pub const FOOT: f64 = 0.0145;
    /// Shank.
    pub const SHANK: f64 = 0.0465;
    /// Thigh.
    pub const THIGH: f64 = 0.100;
    /// Trunk (greater trochanter to glenohumeral joint).
    pub const TRUNK: f64 = 0.497;
    /// Head and neck.
    pub const HEAD_NECK: f64 = 0.081;
    /// Centre of mass of thigh and shank from the proximal joint (fraction).
    pub const LEG_COM: f64 = 0.433;
    /// Upper arm centre of mass from the shoulder.
    pub const UPPER_ARM_COM: f64 = 0.436;
    /// Forearm centre of mass from the elbow.
    pub const FOREARM_COM: f64 = 0.430;
    /// Hand centre of mass from the wrist, as a fraction of the hand
    /// length (0.108 H).
    pub const HAND_COM: f64 = 0.506;
}
