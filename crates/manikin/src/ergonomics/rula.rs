//! RULA, the Rapid Upper Limb Assessment: McAtamney, L. & Corlett, E. N. (1993). RULA: a survey
//! method for the investigation of work-related upper limb disorders. *Applied Ergonomics*
//! 24(2), 91-99. The body-part scores of its Figures 1 and 2, Tables A, B and C, the muscle-use
//! and force scores, and the action levels, as the paper and its scoring sheet give them.
//!
//! Entry points: [`score`], [`Rula`], [`action_level`].
//!
//! Our readings of the rules (the paper's observer judges them): muscle use counts when the
//! posture is mainly static, held over a minute (`static_posture`), which a single planned motion
//! is not unless the caller says so; the load is held intermittently (`static_posture` makes it
//! static); the arms are not supported; the legs are "supported and balanced" when both feet
//! bear the weight.

use super::posture::{Arm, Posture, WRIST_NEUTRAL_DEG};

/// Table A: the upper limb posture score, `[upper arm 1-6][lower arm 1-3][wrist 1-4][twist 1-2]`.
const TABLE_A: [[[[u8; 2]; 4]; 3]; 6] = [
    [
        [[1, 2], [2, 2], [2, 3], [3, 3]],
        [[2, 2], [2, 2], [3, 3], [3, 3]],
        [[2, 3], [3, 3], [3, 3], [4, 4]],
    ],
    [
        [[2, 3], [3, 3], [3, 4], [4, 4]],
        [[3, 3], [3, 3], [3, 4], [4, 4]],
        [[3, 4], [4, 4], [4, 4], [5, 5]],
    ],
    [
        [[3, 3], [4, 4], [4, 4], [5, 5]],
        [[3, 4], [4, 4], [4, 4], [5, 5]],
        [[4, 4], [4, 4], [4, 5], [5, 5]],
    ],
    [
        [[4, 4], [4, 4], [4, 5], [5, 5]],
        [[4, 4], [4, 4], [4, 5], [5, 5]],
        [[4, 4], [4, 5], [5, 5], [6, 6]],
    ],
    [
        [[5, 5], [5, 5], [5, 6], [6, 7]],
        [[5, 6], [6, 6], [6, 7], [7, 7]],
        [[6, 6], [6, 7], [7, 7], [7, 8]],
    ],
    [
        [[7, 7], [7, 7], [7, 8], [8, 9]],
        [[8, 8], [8, 8], [8, 9], [9, 9]],
        [[9, 9], [9, 9], [9, 9], [9, 9]],
    ],
];

/// Table B: the neck, trunk and leg posture score, `[neck 1-6][trunk 1-6][legs 1-2]`.
const TABLE_B: [[[u8; 2]; 6]; 6] = [
    [[1, 3], [2, 3], [3, 4], [5, 5], [6, 6], [7, 7]],
    [[2, 3], [2, 3], [4, 5], [5, 5], [6, 7], [7, 7]],
    [[3, 3], [3, 4], [4, 5], [5, 6], [6, 7], [7, 7]],
    [[5, 5], [5, 6], [6, 7], [7, 7], [7, 7], [8, 8]],
    [[7, 7], [7, 7], [7, 8], [8, 8], [8, 8], [8, 8]],
    [[8, 8], [8, 8], [8, 8], [8, 9], [9, 9], [9, 9]],
];

/// Table C: the grand score, `[score C 1-8+][score D 1-7+]`.
const TABLE_C: [[u8; 7]; 8] = [
    [1, 2, 3, 3, 4, 5, 5],
    [2, 2, 3, 4, 4, 5, 5],
    [3, 3, 3, 4, 4, 5, 6],
    [3, 3, 3, 4, 5, 6, 6],
    [4, 4, 4, 5, 6, 7, 7],
    [4, 4, 5, 6, 6, 7, 7],
    [5, 5, 6, 6, 7, 7, 7],
    [5, 5, 6, 7, 7, 7, 7],
];

/// One posture's RULA scores (of the worse arm).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Rula {
    /// The grand score, 1 to 7.
    pub score: u8,
    /// Score C (arm and wrist, with muscle use and force) of the worse arm.
    pub c: u8,
    /// Score D (neck, trunk and legs, with muscle use and force).
    pub d: u8,
    /// Which arm scored worse (0 left, 1 right).
    pub arm: u8,
    /// That arm's upper arm, lower arm, wrist and wrist twist scores, then the neck, trunk and
    /// legs scores.
    pub parts: [u8; 7],
}

impl Rula {
    /// The body-part and summary scores by name, for the report.
    pub fn named_parts(&self) -> Vec<(&'static str, u8)> {
        let names = [
            "upper arm",
            "lower arm",
            "wrist",
            "wrist twist",
            "neck",
            "trunk",
            "legs",
        ];
        let mut v: Vec<(&'static str, u8)> = names.into_iter().zip(self.parts).collect();
        v.extend([
            ("score C (arm)", self.c),
            ("score D (neck, trunk, legs)", self.d),
            ("arm (0 left, 1 right)", self.arm),
        ]);
        v
    }
}

/// The action level of a grand score: 1 acceptable (1-2), 2 investigate further (3-4),
/// 3 investigate and change soon (5-6), 4 investigate and change immediately (7).
pub fn action_level(score: u8) -> u8 {
    match score {
        0..=2 => 1,
        3..=4 => 2,
        5..=6 => 3,
        _ => 4,
    }
}

/// What an action level (1-4) asks for (McAtamney & Corlett 1993).
pub fn action_meaning(level: u8) -> &'static str {
    match level {
        0 | 1 => "acceptable",
        2 => "investigate further",
        3 => "investigate further and change soon",
        _ => "investigate and change immediately",
    }
}

/// The upper arm's score (1-6) from its elevation (deg; negative: extension) and adjustments.
pub(super) fn upper_arm(a: &Arm) -> u8 {
    let x = a.upper_arm_deg;
    let base: i32 = if x < -20.0 {
        2
    } else if x <= 20.0 {
        1
    } else if x <= 45.0 {
        2
    } else if x <= 90.0 {
        3
    } else {
        4
    };
    (base + i32::from(a.raised) + i32::from(a.abducted)).clamp(1, 6) as u8
}

/// The lower arm's base score: 1 for 60-100 degrees of elbow flexion, else 2.
pub(super) fn lower_arm_base(a: &Arm) -> u8 {
    if (60.0..=100.0).contains(&a.elbow_deg) {
        1
    } else {
        2
    }
}

fn wrist(a: &Arm) -> u8 {
    let w = a.wrist_deg.abs();
    let base = if w <= WRIST_NEUTRAL_DEG {
        1
    } else if w <= 15.0 {
        2
    } else {
        3
    };
    base + u8::from(a.wrist_deviated)
}

/// The force or load score: 0 under 2 kg intermittent; 1 for 2-10 kg intermittent; 2 for 2-10
/// kg static or more than 10 kg intermittent; 3 for more than 10 kg static.
fn force(kg: f64, static_posture: bool) -> u8 {
    match (kg, static_posture) {
        (k, _) if k < 2.0 => 0,
        (k, false) if k <= 10.0 => 1,
        (k, true) if k <= 10.0 => 2,
        (_, false) => 2,
        (_, true) => 3,
    }
}

/// Score C of one arm, and its upper arm, lower arm, wrist and twist scores.
fn arm_score(a: &Arm, static_posture: bool) -> (u8, [u8; 4]) {
    let ua = upper_arm(a);
    let la = (lower_arm_base(a) + u8::from(a.across_or_out)).min(3);
    let wr = wrist(a).min(4);
    let twist: u8 = if a.twist_at_end { 2 } else { 1 };
    let table = TABLE_A[usize::from(ua - 1)][usize::from(la - 1)][usize::from(wr - 1)]
        [usize::from(twist - 1)];
    (
        table + u8::from(static_posture) + force(a.load_kg, static_posture),
        [ua, la, wr, twist],
    )
}

/// The RULA scores of a posture; `static_posture`: held over a minute.
pub fn score(p: &Posture, static_posture: bool) -> Rula {
    let neck = if p.neck_deg < -super::posture::NECK_EXTENSION_DEG {
        4
    } else if p.neck_deg <= 10.0 {
        1
    } else if p.neck_deg <= 20.0 {
        2
    } else {
        3
    } + u8::from(p.neck_twisted)
        + u8::from(p.neck_side_bent);
    // (standing, the trunk is never "well supported" seated: upright standing scores 2, the
    // sheet's 0-20 degrees band)
    let t = p.trunk_deg.abs();
    let trunk = if t <= 20.0 {
        2
    } else if t <= 60.0 {
        3
    } else {
        4
    } + u8::from(p.trunk_twisted)
        + u8::from(p.trunk_side_bent);
    let legs = if p.both_feet { 1 } else { 2 };
    let b = TABLE_B[usize::from(neck.min(6) - 1)][usize::from(trunk.min(6) - 1)][legs - 1];
    let d = b + u8::from(static_posture) + force(p.load_kg, static_posture);
    let cs = [
        arm_score(&p.arms[0], static_posture),
        arm_score(&p.arms[1], static_posture),
    ];
    let arm = u8::from(cs[1].0 > cs[0].0);
    let (c, [ua, la, wr, tw]) = cs[usize::from(arm)];
    Rula {
        score: TABLE_C[usize::from(c.clamp(1, 8) - 1)][usize::from(d.clamp(1, 7) - 1)],
        c,
        d,
        arm,
        parts: [ua, la, wr, tw, neck.min(6), trunk.min(6), legs as u8],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arm(upper: f64, elbow: f64, wrist: f64, kg: f64) -> Arm {
        Arm {
            upper_arm_deg: upper,
            elbow_deg: elbow,
            wrist_deg: wrist,
            load_kg: kg,
            ..Arm::default()
        }
    }

    #[test]
    fn hand_worked_cases_of_the_scoring_sheet() {
        // Case 1, by hand on the sheet: upper arm 50 deg flexed (3) and abducted (+1) = 4;
        // lower arm 110 deg (2); wrist 20 deg flexed (3), twist mid-range (1): Table A row
        // (4, 2), column (3, 1) = 4; no muscle use; 5 kg intermittent (+1): C = 5. Neck 15 deg
        // (2); trunk 30 deg (3); legs balanced (1): Table B (2, 3, 1) = 4, + 1 for the load:
        // D = 5. Table C (5, 5) = 6: action level 3.
        let mut right = arm(50.0, 110.0, 20.0, 5.0);
        right.abducted = true;
        let p = Posture {
            trunk_deg: 30.0,
            neck_deg: 15.0,
            both_feet: true,
            arms: [arm(10.0, 80.0, 0.0, 0.0), right],
            load_kg: 5.0,
            ..Posture::default()
        };
        let r = score(&p, false);
        assert_eq!((r.c, r.d, r.score, r.arm), (5, 5, 6, 1), "{r:?}");
        assert_eq!(action_level(r.score), 3);
        // Case 2, a relaxed stand: arms hanging (1), elbows at 80 (1), wrists neutral (1),
        // twist mid-range: Table A = 1, C = 1. Neck 5 (1), trunk upright standing (2), legs
        // (1): Table B (1, 2, 1) = 2 = D. Table C (1, 2) = 2: acceptable.
        let p = Posture {
            neck_deg: 5.0,
            both_feet: true,
            arms: [arm(0.0, 80.0, 0.0, 0.0), arm(0.0, 80.0, 0.0, 0.0)],
            ..Posture::default()
        };
        let r = score(&p, false);
        assert_eq!((r.c, r.d, r.score), (1, 2, 2), "{r:?}");
        assert_eq!(action_level(r.score), 1);
        // Case 3, the worst: arm over the head (4), raised (+1), abducted (+1) = 6; elbow
        // straight (2) out to the side (+1) = 3; wrist bent 30 (3) and deviated (+1) = 4,
        // twisted to the end (2): Table A = 9; static (+1), 12 kg static (+3): C = 13 -> 8.
        // Neck extended (4), twisted (+1), side-bent (+1) = 6; trunk 70 (4), twisted,
        // side-bent = 6; one foot (2): Table B = 9, + 1 + 3: D = 13 -> 7. Table C (8, 7) = 7.
        let worst = Arm {
            upper_arm_deg: 120.0,
            raised: true,
            abducted: true,
            elbow_deg: 0.0,
            across_or_out: true,
            wrist_deg: 30.0,
            wrist_deviated: true,
            twist_at_end: true,
            load_kg: 12.0,
            ..Arm::default()
        };
        let p = Posture {
            trunk_deg: 70.0,
            trunk_twisted: true,
            trunk_side_bent: true,
            neck_deg: -20.0,
            neck_twisted: true,
            neck_side_bent: true,
            both_feet: false,
            arms: [worst, worst],
            load_kg: 12.0,
            ..Posture::default()
        };
        let r = score(&p, true);
        assert_eq!((r.c, r.d, r.score), (13, 13, 7), "{r:?}");
        assert_eq!(action_level(7), 4);
    }

    #[test]
    fn bands_change_at_the_sheets_angles() {
        let a = |x: f64| upper_arm(&arm(x, 80.0, 0.0, 0.0));
        assert_eq!(
            [a(-30.0), a(-10.0), a(20.0), a(30.0), a(60.0), a(100.0)],
            [2, 1, 1, 2, 3, 4]
        );
        assert_eq!(lower_arm_base(&arm(0.0, 59.0, 0.0, 0.0)), 2);
        assert_eq!(lower_arm_base(&arm(0.0, 100.0, 0.0, 0.0)), 1);
        assert_eq!(
            [
                force(1.9, false),
                force(2.0, false),
                force(5.0, true),
                force(11.0, false),
                force(11.0, true)
            ],
            [0, 1, 2, 2, 3]
        );
    }
}
