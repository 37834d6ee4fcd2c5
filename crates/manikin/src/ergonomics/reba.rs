//! REBA, the Rapid Entire Body Assessment: Hignett, S. & McAtamney, L. (2000). Rapid Entire
//! Body Assessment (REBA). *Applied Ergonomics* 31(2), 201-205. The body-part scores, Tables A,
//! B and C, the load, coupling and activity scores, and the risk levels of its scoring sheet.
//!
//! Entry points: [`score`], [`Reba`], [`risk_level`].
//!
//! Our readings: coupling is "good" (0) unless the caller says otherwise (the planner knows
//! nothing of handles); the activity score counts a static posture held over a minute
//! (`static_posture`); no shock loads; the legs bear weight on both feet or on one.

use super::posture::{Arm, Posture};
use super::rula::{lower_arm_base, upper_arm as rula_upper_arm};

/// Table A: `[trunk 1-5][neck 1-3][legs 1-4]`.
const TABLE_A: [[[u8; 4]; 3]; 5] = [
    [[1, 2, 3, 4], [1, 2, 3, 4], [3, 3, 5, 6]],
    [[2, 3, 4, 5], [3, 4, 5, 6], [4, 5, 6, 7]],
    [[2, 4, 5, 6], [4, 5, 6, 7], [5, 6, 7, 8]],
    [[3, 5, 6, 7], [5, 6, 7, 8], [6, 7, 8, 9]],
    [[4, 6, 7, 8], [6, 7, 8, 9], [7, 8, 9, 9]],
];

/// Table B: `[upper arm 1-6][lower arm 1-2][wrist 1-3]`.
const TABLE_B: [[[u8; 3]; 2]; 6] = [
    [[1, 2, 2], [1, 2, 3]],
    [[1, 2, 3], [2, 3, 4]],
    [[3, 4, 5], [4, 5, 5]],
    [[4, 5, 5], [5, 6, 7]],
    [[6, 7, 8], [7, 8, 8]],
    [[7, 8, 8], [8, 9, 9]],
];

/// Table C: `[score A 1-12][score B 1-12]`.
const TABLE_C: [[u8; 12]; 12] = [
    [1, 1, 1, 2, 3, 3, 4, 5, 6, 7, 7, 7],
    [1, 2, 2, 3, 4, 4, 5, 6, 6, 7, 7, 8],
    [2, 3, 3, 3, 4, 5, 6, 7, 7, 8, 8, 8],
    [3, 4, 4, 4, 5, 6, 7, 8, 8, 9, 9, 9],
    [4, 4, 4, 5, 6, 7, 8, 8, 9, 9, 9, 9],
    [6, 6, 6, 7, 8, 8, 9, 9, 10, 10, 10, 10],
    [7, 7, 7, 8, 9, 9, 9, 10, 10, 11, 11, 11],
    [8, 8, 8, 9, 10, 10, 10, 10, 10, 11, 11, 11],
    [9, 9, 9, 10, 10, 10, 11, 11, 11, 12, 12, 12],
    [10, 10, 10, 11, 11, 11, 11, 12, 12, 12, 12, 12],
    [11, 11, 11, 11, 12, 12, 12, 12, 12, 12, 12, 12],
    [12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12],
];

/// The trunk counts as upright within this inclination (deg).
pub const UPRIGHT_DEG: f64 = 5.0;

/// One posture's REBA scores.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Reba {
    /// The REBA score, 1 to 15.
    pub score: u8,
    /// Score A (trunk, neck, legs, with the load).
    pub a: u8,
    /// Score B (the worse arm, with coupling).
    pub b: u8,
    /// The trunk, neck and legs scores, then the worse arm's upper arm, lower arm and wrist
    /// scores.
    pub parts: [u8; 6],
}

impl Reba {
    /// The body-part and summary scores by name, for the report.
    pub fn named_parts(&self) -> Vec<(&'static str, u8)> {
        let names = ["trunk", "neck", "legs", "upper arm", "lower arm", "wrist"];
        let mut v: Vec<(&'static str, u8)> = names.into_iter().zip(self.parts).collect();
        v.extend([("score A", self.a), ("score B", self.b)]);
        v
    }
}

/// The risk level of a score: 0 negligible (1), 1 low (2-3), 2 medium (4-7), 3 high (8-10),
/// 4 very high (11-15).
pub fn risk_level(score: u8) -> u8 {
    match score {
        0..=1 => 0,
        2..=3 => 1,
        4..=7 => 2,
        8..=10 => 3,
        _ => 4,
    }
}

/// What a risk level (0-4) means (Hignett & McAtamney 2000).
pub fn risk_meaning(level: u8) -> &'static str {
    match level {
        0 => "negligible risk",
        1 => "low risk, change may be needed",
        2 => "medium risk, investigate further, change soon",
        3 => "high risk, investigate and implement change",
        _ => "very high risk, implement change",
    }
}

fn arm_score(a: &Arm, coupling: u8) -> (u8, [u8; 3]) {
    // (the upper arm's bands are RULA's; REBA's own adjustment: abducted or rotated)
    let plain = Arm {
        abducted: a.abducted || a.rotated,
        ..*a
    };
    let ua = rula_upper_arm(&plain);
    let la = lower_arm_base(a);
    let wr = if a.wrist_deg.abs() <= 15.0 { 1 } else { 2 }
        + u8::from(a.wrist_deviated || a.twist_at_end);
    let wr = wr.min(3);
    (
        TABLE_B[usize::from(ua - 1)][usize::from(la - 1)][usize::from(wr - 1)] + coupling,
        [ua, la, wr],
    )
}

/// The REBA scores of a posture; `coupling` 0 (good) to 3 (unacceptable); `static_posture`:
/// held over a minute.
pub fn score(p: &Posture, coupling: u8, static_posture: bool) -> Reba {
    let t = p.trunk_deg;
    let trunk = if t.abs() <= UPRIGHT_DEG {
        1
    } else if (-20.0..=20.0).contains(&t) {
        2
    } else if t <= 60.0 {
        3
    } else {
        4
    } + u8::from(p.trunk_twisted || p.trunk_side_bent);
    let neck = if (0.0..=20.0).contains(&p.neck_deg) {
        1
    } else {
        2
    } + u8::from(p.neck_twisted || p.neck_side_bent);
    let legs: u8 = if p.both_feet { 1 } else { 2 }
        + if p.knee_deg > 60.0 {
            2
        } else if p.knee_deg >= 30.0 {
            1
        } else {
            0
        };
    let load = if p.load_kg < 5.0 {
        0
    } else if p.load_kg <= 10.0 {
        1
    } else {
        2
    };
    let a = TABLE_A[usize::from(trunk.min(5) - 1)][usize::from(neck.min(3) - 1)]
        [usize::from(legs.min(4) - 1)]
        + load;
    let arms = [
        arm_score(&p.arms[0], coupling),
        arm_score(&p.arms[1], coupling),
    ];
    let (b, [ua, la, wr]) = if arms[1].0 > arms[0].0 {
        arms[1]
    } else {
        arms[0]
    };
    let c = TABLE_C[usize::from(a.clamp(1, 12) - 1)][usize::from(b.clamp(1, 12) - 1)];
    Reba {
        score: c + u8::from(static_posture),
        a,
        b,
        parts: [trunk.min(5), neck.min(3), legs.min(4), ua, la, wr],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm(upper: f64, elbow: f64, wrist: f64) -> Arm {
        Arm {
            upper_arm_deg: upper,
            elbow_deg: elbow,
            wrist_deg: wrist,
            ..Arm::default()
        }
    }

    #[test]
    fn hand_worked_cases_of_the_scoring_sheet() {
        // Case 1, by hand on the sheet: trunk 30 deg flexed (3); neck 25 deg (2); both feet,
        // knees 40 deg (1 + 1 = 2): Table A (3, 2, 2) = 5; 8 kg (+1): A = 6. Upper arm 50 deg
        // (3); lower arm 110 (2); wrist 20 (2): Table B (3, 2, 2) = 5; coupling fair (+1):
        // B = 6. Table C (6, 6) = 8; no activity: 8, high risk.
        let p = Posture {
            trunk_deg: 30.0,
            neck_deg: 25.0,
            knee_deg: 40.0,
            both_feet: true,
            arms: [arm(10.0, 80.0, 0.0), arm(50.0, 110.0, 20.0)],
            load_kg: 8.0,
            ..Posture::default()
        };
        let r = score(&p, 1, false);
        assert_eq!((r.a, r.b, r.score), (6, 6, 8), "{r:?}");
        assert_eq!(risk_level(r.score), 3);
        // Case 2, standing at ease: trunk upright (1), neck 10 (1), both feet, knees straight
        // (1): Table A = 1; no load: A = 1. Arms hanging (1), elbows 80 (1), wrists 0 (1):
        // Table B = 1, good coupling: B = 1. Table C (1, 1) = 1: negligible.
        let p = Posture {
            neck_deg: 10.0,
            both_feet: true,
            arms: [arm(0.0, 80.0, 0.0), arm(0.0, 80.0, 0.0)],
            ..Posture::default()
        };
        let r = score(&p, 0, false);
        assert_eq!((r.a, r.b, r.score), (1, 1, 1), "{r:?}");
        assert_eq!(risk_level(1), 0);
        // Case 3: trunk 70 flexed and twisted (4 + 1 = 5), neck extended and twisted (2 + 1 =
        // 3), one foot, knees 70 (2 + 2 = 4): Table A (5, 3, 4) = 9, 12 kg (+2): A = 11. Upper
        // arm 100 (4) raised (+1) rotated (+1) = 6; lower arm 30 (2); wrist 30 (2) twisted (+1)
        // = 3: Table B (6, 2, 3) = 9, coupling poor (+2): B = 11. Table C (11, 11) = 12, held
        // static (+1): 13, very high.
        let worst = Arm {
            upper_arm_deg: 100.0,
            raised: true,
            rotated: true,
            elbow_deg: 30.0,
            wrist_deg: 30.0,
            twist_at_end: true,
            ..Arm::default()
        };
        let p = Posture {
            trunk_deg: 70.0,
            trunk_twisted: true,
            neck_deg: -10.0,
            neck_twisted: true,
            knee_deg: 70.0,
            both_feet: false,
            arms: [worst, arm(0.0, 80.0, 0.0)],
            load_kg: 12.0,
            ..Posture::default()
        };
        let r = score(&p, 2, true);
        assert_eq!((r.a, r.b, r.score), (11, 11, 13), "{r:?}");
        assert_eq!(risk_level(13), 4);
    }

    #[test]
    fn trunk_bands() {
        let s = |t: f64| {
            let p = Posture {
                trunk_deg: t,
                both_feet: true,
                arms: [arm(0.0, 80.0, 0.0); 2],
                ..Posture::default()
            };
            score(&p, 0, false).a
        };
        // Table A with neck 1 and legs 1: trunk 1 -> 1, 2 -> 2, 3 -> 2, 4 -> 3.
        assert_eq!(
            [s(0.0), s(-15.0), s(15.0), s(-30.0), s(40.0), s(80.0)],
            [1, 2, 2, 2, 2, 3]
        );
    }
}
