//! Joint ranges of motion of the default human, with their sources.
//!
//! Main source: American Academy of Orthopaedic Surgeons (1965). *Joint Motion: Method of
//! Measuring and Recording*, average ranges of motion in degrees from the neutral position, as
//! reprinted in Greene, W. B. & Heckman, J. D. (1994). *The Clinical Measurement of Joint Motion*,
//! AAOS, **Appendix (table of average ranges)**. Values used (deg):
//!
//! | joint | motion | range |
//! |---|---|---|
//! | cervical spine | flexion / extension / lateral bending / rotation | 45 / 45 / 45 / 60 |
//! | thoracolumbar spine | flexion / extension / lateral bending / rotation | 80 / 25 / 35 / 45 |
//! | shoulder | flexion / extension / abduction / internal / external rotation | 180 / 60 / 180 / 70 / 90 |
//! | elbow | flexion | 150 |
//! | forearm | pronation / supination | 80 / 80 |
//! | wrist | flexion / extension / radial / ulnar deviation | 80 / 70 / 20 / 30 |
//! | hip | flexion / extension / abduction / adduction / internal / external rotation | 120 / 30 / 45 / 30 / 45 / 45 |
//! | knee | flexion | 135 |
//! | ankle | plantar flexion / dorsiflexion / inversion / eversion | 50 / 20 / 35 / 15 |
//!
//! Where our joints split one clinical motion between two joints, the split is ours and stated:
//! thoracolumbar motion is shared between `lumbar` and `thoracic` (flexion 50 + 30, extension
//! 15 + 10, lateral bending 20 + 15, rotation 10 + 35: the lumbar spine turns little, the
//! thoracic spine most). Shoulder adduction past neutral (the arm crossing in front of the body)
//! is limited to 30 deg, the cross-body range of the same source's horizontal adduction being
//! reached through flexion first.
//!
//! Sternoclavicular motion is not in the AAOS table. Ranges for the clavicle follow the
//! maxima measured by Ludewig, P. M. et al. (2009). Motion of the shoulder complex during
//! multiplanar humeral elevation. *J Bone Joint Surg Am* 91(2), 378-389 (clavicle elevation up
//! to about 15 deg and retraction up to about 30 deg during arm elevation), widened to active
//! shrugging: elevation -5 to 35 deg, protraction -30 (retraction) to 15 deg.

/// A range of motion (deg): `(lower, upper)`, positive in the DOF's named direction.
pub type RangeDeg = (f64, f64);

/// Cervical flexion (+) / extension (-).
pub const NECK_FLEXION: RangeDeg = (-45.0, 45.0);
/// Cervical lateral bending, left (+) / right (-).
pub const NECK_LATERAL: RangeDeg = (-45.0, 45.0);
/// Cervical rotation, left (+) / right (-).
pub const NECK_ROTATION: RangeDeg = (-60.0, 60.0);
/// The pelvis's forward (+) / backward (-) tilt as a free root (not a clinical range: see
/// `human::free_pelvis`).
pub const PELVIS_TILT: RangeDeg = (-20.0, 90.0);
/// Lumbar flexion (+) / extension (-): our share of thoracolumbar 80 / 25.
pub const LUMBAR_FLEXION: RangeDeg = (-15.0, 50.0);
/// Lumbar lateral bending: our share of thoracolumbar 35.
pub const LUMBAR_LATERAL: RangeDeg = (-20.0, 20.0);
/// Lumbar rotation: our share of thoracolumbar 45.
pub const LUMBAR_ROTATION: RangeDeg = (-10.0, 10.0);
/// Thoracic flexion (+) / extension (-).
pub const THORACIC_FLEXION: RangeDeg = (-10.0, 30.0);
/// Thoracic lateral bending.
pub const THORACIC_LATERAL: RangeDeg = (-15.0, 15.0);
/// Thoracic rotation.
pub const THORACIC_ROTATION: RangeDeg = (-35.0, 35.0);
/// Clavicle elevation (+) / depression (-) (Ludewig et al. 2009, widened).
pub const CLAVICLE_ELEVATION: RangeDeg = (-5.0, 35.0);
/// Clavicle protraction (+) / retraction (-) (Ludewig et al. 2009, widened).
pub const CLAVICLE_PROTRACTION: RangeDeg = (-30.0, 15.0);
/// Shoulder flexion (+) / extension (-).
pub const SHOULDER_FLEXION: RangeDeg = (-60.0, 180.0);
/// Shoulder abduction (+) / adduction (-).
pub const SHOULDER_ABDUCTION: RangeDeg = (-30.0, 180.0);
/// Shoulder internal (+) / external (-) rotation.
pub const SHOULDER_ROTATION: RangeDeg = (-90.0, 70.0);
/// Elbow flexion.
pub const ELBOW_FLEXION: RangeDeg = (0.0, 150.0);
/// Forearm pronation (+) / supination (-), from mid-prone (palm facing the body).
pub const FOREARM_PRONATION: RangeDeg = (-80.0, 80.0);
/// Wrist flexion (+) / extension (-).
pub const WRIST_FLEXION: RangeDeg = (-70.0, 80.0);
/// Wrist radial (+) / ulnar (-) deviation.
pub const WRIST_DEVIATION: RangeDeg = (-30.0, 20.0);
/// Hip flexion (+) / extension (-).
pub const HIP_FLEXION: RangeDeg = (-30.0, 120.0);
/// Hip abduction (+) / adduction (-).
pub const HIP_ABDUCTION: RangeDeg = (-30.0, 45.0);
/// Hip internal (+) / external (-) rotation.
pub const HIP_ROTATION: RangeDeg = (-45.0, 45.0);
/// Knee flexion.
pub const KNEE_FLEXION: RangeDeg = (0.0, 135.0);
/// Ankle dorsiflexion (+) / plantar flexion (-). Dorsiflexion to 35 deg, past the AAOS table's
/// 20: that is the active range with the foot free, while a standing figure bends its ankles
/// under its weight, and weight-bearing dorsiflexion (the knee-to-wall lunge) measures about 40
/// deg in healthy adults (Bennell, K. et al. (1998). Intra-rater and inter-rater reliability of
/// a weight-bearing lunge measure of ankle dorsiflexion. *Aust J Physiother* 44(3), 175-180).
pub const ANKLE_DORSIFLEXION: RangeDeg = (-50.0, 35.0);
/// Ankle (subtalar) inversion (+) / eversion (-).
pub const ANKLE_INVERSION: RangeDeg = (-15.0, 35.0);
