//! Timing like a person's: minimum-jerk traversal within human speed limits.

use super::super::playback;
use super::super::playback::MIN_DURATION_S;
use super::super::problem::Problem;
use super::super::quality::{hand_links, walks};
use super::super::settings::Settings;
use super::{
    ArcPath, FRAME_RATE_HZ, HAND_PEAK_M_S, HAND_WORLD_PEAK_M_S, JOINT_PEAK_RAD_S, WALK_PEAK_M_S,
};
use crate::cspace::{Config, FRAME_STEP};
use crate::kinematics::{forward_kinematics, KinematicsData};

/// Step 3: the frames and their times: the samples' polyline traversed by minimum-jerk timing
/// of its arc length (joints in rad, root in m, heading in rad), for the duration of the module
/// docs, at [`FRAME_RATE_HZ`] or more, and at most one [`FRAME_STEP`] apart.
pub(super) fn timed(
    problem: &Problem,
    settings: &Settings,
    samples: &[Config],
) -> (Vec<Config>, Vec<f64>) {
    let line = ArcPath::new(samples);
    let total = line.length();
    let at = |s: f64| line.at(s);
    let frames_at = |n: usize| -> Vec<Config> {
        if samples.len() < 2 || total <= 0.0 {
            return vec![samples[0].clone(), samples[samples.len() - 1].clone()];
        }
        let mut f: Vec<Config> = (0..n)
            .map(|k| {
                let tau = k as f64 / (n - 1) as f64;
                at(total * tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau))
            })
            .collect();
        f[0] = samples[0].clone();
        f[n - 1] = samples[samples.len() - 1].clone();
        f
    };
    // Peaks at a duration of 1 s; speeds scale as 1 / duration.
    let probe = frames_at(400);
    let dt = 1.0 / 399.0;
    let (joint, hand, hand_world, walk) = peaks(problem, &probe, dt);
    let mut duration = (joint / JOINT_PEAK_RAD_S)
        .max(hand / HAND_PEAK_M_S)
        .max(hand_world / HAND_WORLD_PEAK_M_S)
        .max(walk / WALK_PEAK_M_S)
        .max(MIN_DURATION_S);
    if let Some(d) = settings.motion.duration_s {
        duration = d;
    }
    duration /= settings.motion.speed_scale;
    let mut n = ((duration * FRAME_RATE_HZ).ceil() as usize + 1).max(settings.playback_frames);
    let mut frames = frames_at(n);
    while n < playback::MAX_FRAMES
        && frames
            .windows(2)
            .any(|w| FRAME_STEP.steps(&w[0], &w[1]) > 1.0)
    {
        n = (2 * n - 1).min(playback::MAX_FRAMES);
        frames = frames_at(n);
    }
    let n = frames.len();
    let times = (0..n)
        .map(|k| duration * k as f64 / (n - 1) as f64)
        .collect();
    (frames, times)
}

/// Peak joint speed (rad/s), hand-tip speed (m/s; in the root frame when the root moves, and
/// in the world) and root speed (m/s) of frames `dt` apart.
fn peaks(problem: &Problem, frames: &[Config], dt: f64) -> (f64, f64, f64, f64) {
    let fig = &problem.figure;
    let hands = hand_links(fig);
    // A walking figure's hands are limited in its root frame: their reach, not the walk.
    let walks = walks(frames);
    let mut data = KinematicsData::new(fig);
    let mut tips: Vec<Vec<crate::geometry::Vec3>> = Vec::with_capacity(frames.len());
    let mut world: Vec<Vec<crate::geometry::Vec3>> = Vec::with_capacity(frames.len());
    for c in frames {
        forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
        let frame = if walks {
            c.root.transform().inverse()
        } else {
            crate::geometry::Transform::IDENTITY
        };
        let at: Vec<crate::geometry::Vec3> = hands
            .iter()
            .map(|&l| data.world_from_link[l].transform_point(fig.links()[l].tip_m))
            .collect();
        tips.push(at.iter().map(|p| frame.transform_point(*p)).collect());
        world.push(at);
    }
    let (mut joint, mut hand, mut walk) = (0.0f64, 0.0f64, 0.0f64);
    let hand_world = world
        .windows(2)
        .flat_map(|t| t[0].iter().zip(&t[1]).map(|(a, b)| (*b - *a).length() / dt))
        .fold(0.0, f64::max);
    for (w, t) in frames.windows(2).zip(tips.windows(2)) {
        for (a, b) in w[0].q.iter().zip(&w[1].q) {
            joint = joint.max((b - a).abs() / dt);
        }
        for (a, b) in t[0].iter().zip(&t[1]) {
            hand = hand.max((*b - *a).length() / dt);
        }
        let dr = (w[1].root.x_m - w[0].root.x_m).hypot(w[1].root.y_m - w[0].root.y_m);
        walk = walk.max(dr / dt);
    }
    (joint, hand, hand_world, walk)
}
