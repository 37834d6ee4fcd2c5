//! The *pull back* and *reducing moment* route: the report's section 11.4 refines a found path
//! by "motion heuristics such as Available Torque, Reducing Moment and Pull Back" (Lee, Wei,
//! Zhao & Badler 1990, "Strength guided motion", Computer Graphics 24(4)). A load is drawn back
//! towards the body before it is moved past what is in its way and put out again at the end, as
//! people lift: held close, it loads the shoulders and back less. Here that is a candidate path
//! the refinement starts from instead of the played one ([`route`]): each moving hand goes from
//! its start to its goal along the straight line between, drawn straight back by as little as
//! keeps every posture free, the draw-back profile pulled taut (the shortest such path); the
//! hand's orientation turns evenly from the start's to the goal's, so a held load keeps its
//! attitude; the still hands stay. The figure follows its hands by damped least squares from
//! the posture before, the trunk weighted less than the arms, the other DOFs pulled towards the
//! straight line from the start posture to the goal's and away from the ends of their ranges.
//! Where that bends a joint near a limit on the way, the route is followed once more with each
//! hand's orientation let stray up to [`ORIENTATION_SLACK_RAD`] from the even turn, and the
//! following that spends less time near the limits is kept. A route is kept only when every
//! posture and every step between is free under the refinement's rule (the margin, and no
//! DOF's utilization over the played peak).

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::super::problem::Problem;
use super::super::quality::{hand_links, near_limit};
use super::Checker;
use crate::cspace::Config;
use crate::geometry::{Quat, Vec3};
use crate::ids::{DofId, LinkId};
use crate::kinematics::ik::{limit_push, COMFORT_MARGIN_RAD};
use crate::kinematics::{
    dofs_moving, forward_kinematics, point_jacobian, rotation_jacobian, KinematicsData,
};

/// How the figure follows its hands: the pull of the DOFs towards the straight line from the
/// start posture to the goal's (per step), and the weight of the trunk's DOFs in the hands'
/// least squares (below 1: the arms carry the load's motion more than the trunk).
#[derive(Clone, Copy, Debug)]
struct Style {
    line_pull: f64,
    trunk: f64,
}

/// Random nudges a route's step tries when no style's posture is free, and their size (rad,
/// each DOF at most).
const NUDGES: usize = 24;
/// See [`NUDGES`].
const NUDGE_RAD: f64 = 0.15;

/// Random nudges tried per draw-back at a share of the way that has no free one.
const GRID_NUDGES: usize = 4;

/// `c` with each DOF that moves the hands nudged by up to [`NUDGE_RAD`], within its limits.
fn nudged(arms: &Arms, c: &Config, rng: &mut ChaCha8Rng) -> Config {
    let mut seed = c.clone();
    for d in arms.dofs {
        let dof = arms.problem.figure.dof(*d);
        let x = &mut seed.q[d.index()];
        let u: f64 = rng.random_range(-1.0..1.0);
        *x = (*x + NUDGE_RAD * u).clamp(dof.lower_rad, dof.upper_rad);
    }
    seed
}

/// The styles a route's step tries, in turn, until its posture is free; the first is the
/// search's.
const STYLES: [Style; 6] = [
    Style {
        line_pull: 0.2,
        trunk: 0.4,
    },
    Style {
        line_pull: 0.05,
        trunk: 0.4,
    },
    Style {
        line_pull: 0.2,
        trunk: 1.0,
    },
    Style {
        line_pull: 1.0,
        trunk: 0.4,
    },
    Style {
        line_pull: 0.05,
        trunk: 1.5,
    },
    Style {
        line_pull: 0.0,
        trunk: 0.2,
    },
];
/// Spacing of the route's postures along the longest hand path (m).
const STEP_M: f64 = 0.01;
/// A hand that moves less than this between the start and the goal is held still (m).
const STILL_M: f64 = 0.01;
/// Tolerances a route's postures keep to their hand targets (m, rad).
const TOLERANCE: (f64, f64) = (2e-3, 2e-2);
/// Weight of orientation in the least-squares rows (m per rad), as the goal IK's.
const ORIENTATION_WEIGHT_M: f64 = crate::defaults::IK_ORIENTATION_WEIGHT_M;

/// How far a hand's orientation may stray from its even turn on the second following of a route
/// (rad; 5 degrees): a person carrying a load lets it turn a little rather than bend a wrist
/// to the end of its range. Kept only where it spends less time near the joints' limits.
const ORIENTATION_SLACK_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// One hand's route: its polyline of tip points and its start and goal orientation.
struct HandRoute {
    link: LinkId,
    points: Vec<Vec3>,
    from: Quat,
    to: Quat,
}

impl HandRoute {
    fn length(&self) -> f64 {
        self.points.windows(2).map(|w| (w[1] - w[0]).length()).sum()
    }

    /// The tip point and orientation at share `f` of the way.
    fn at(&self, f: f64) -> (Vec3, Quat) {
        let total = self.length();
        let rot = self.from.slerp(self.to, f);
        if total <= 0.0 {
            return (self.points[0], rot);
        }
        let mut s = f * total;
        for w in self.points.windows(2) {
            let l = (w[1] - w[0]).length();
            if s <= l && l > 0.0 {
                return (w[0] + (w[1] - w[0]) * (s / l), rot);
            }
            s -= l;
        }
        (self.points[self.points.len() - 1], rot)
    }
}

/// The reducing-moment route from `start` to `goal`: its largest draw-back (m) and its postures
/// about a centimetre of hand travel apart. `None` when the figure walks, no hand moves, or no
/// route is found free.
///
/// Method: the moving hands go from their start to their goal along the straight line between,
/// drawn back horizontally towards the body by a shared amount `w(f)` at share `f` of the way.
/// For each `f` (a centimetre of the line apart) the smallest draw-back of [`DRAW_BACK_STEP_M`]
/// steps up to [`DRAW_BACK_MAX_M`] whose posture (followed by least squares along the line and
/// across the draw-backs) is free is found; `w` is the taut string over those: the least concave
/// profile above them, zero at both ends, whose path is the shortest that keeps above them.
/// Then the route is followed and checked step by step; when a step between the sampled
/// postures is not free, the profile is raised by [`PAD_M`] and tried again.
pub(super) fn route(
    checker: &Checker,
    start: &Config,
    goal: &Config,
) -> Option<(f64, Vec<Config>)> {
    let problem = checker.problem;
    let fig = &problem.figure;
    if start.root != goal.root {
        return None;
    }
    let hands: Vec<LinkId> = hand_links(fig)
        .into_iter()
        .map(LinkId::from_index)
        .collect();
    let mut data = KinematicsData::new(fig);
    let pose = |c: &Config, data: &mut KinematicsData| -> Vec<(Vec3, Quat)> {
        forward_kinematics(fig, &c.root.transform(), &c.q, data);
        hands
            .iter()
            .map(|&l| {
                let t = data.world_from_link[l.index()];
                (t.transform_point(fig.link(l).tip_m), t.rotation)
            })
            .collect()
    };
    let (a, b) = (pose(start, &mut data), pose(goal, &mut data));
    let longest = a
        .iter()
        .zip(&b)
        .map(|(a, b)| (b.0 - a.0).length())
        .fold(0.0, f64::max);
    if longest < STILL_M {
        return None;
    }
    let body = Vec3::new(start.root.x_m, start.root.y_m, 0.0);
    let h = start.root.heading_rad;
    let back = Vec3::new(-h.cos(), -h.sin(), 0.0);
    // The arms and trunk follow the route; the pelvis (a free root) and held limbs stay as
    // they are (the route is the upper body's).
    let dofs: Vec<DofId> = dofs_moving(fig, &hands)
        .into_iter()
        .filter(|d| !fig.is_root_dof(*d) && !problem.limb_holds.is_held(*d))
        .collect();
    // The DOFs every hand's chain shares (the trunk's) move less than the arms' own.
    let shared: Vec<bool> = dofs
        .iter()
        .map(|d| hands.iter().all(|h| fig.dof_moves_link(*d, *h)))
        .collect();
    let lead = Lead {
        checker,
        arms: Arms {
            problem,
            dofs: &dofs,
            shared: &shared,
        },
        hands: &hands,
        ends: a.iter().zip(&b).map(|(a, b)| (*a, *b)).collect(),
        body,
        back,
        start,
        goal,
    };
    let n = ((longest / STEP_M).ceil() as usize).max(2);
    let least = lead.least_draw_backs(n, &mut data)?;
    let mut pad = 0.0;
    for _ in 0..3 {
        let profile = taut(&least, pad);
        let largest = profile.iter().map(|p| p.1).fold(0.0, f64::max);
        let routes: Vec<HandRoute> = (0..hands.len())
            .map(|h| lead.hand_route(h, &profile))
            .collect();
        if let Some(path) = follow(checker, &lead.arms, 0.0, &routes, start, goal, &mut data) {
            // Followed again with the hands' orientation let stray a little, kept if it spends
            // less time near the limits.
            let near = near_limit_postures(fig, &dofs, &path);
            if near > 0 {
                let slack = ORIENTATION_SLACK_RAD;
                if let Some(other) =
                    follow(checker, &lead.arms, slack, &routes, start, goal, &mut data)
                {
                    if near_limit_postures(fig, &dofs, &other) < near {
                        return Some((largest, other));
                    }
                }
            }
            return Some((largest, path));
        }
        pad += PAD_M;
    }
    None
}

/// How many postures of `path` have one of `dofs` near a limit ([`near_limit`]) that it
/// is not within at the start or the goal (the time the route itself spends there).
fn near_limit_postures(fig: &crate::model::Figure, dofs: &[DofId], path: &[Config]) -> usize {
    let near = |d: &DofId, c: &Config| near_limit(fig.dof(*d), c.q[d.index()]);
    let (Some(first), Some(last)) = (path.first(), path.last()) else {
        return 0;
    };
    let ends: Vec<bool> = dofs
        .iter()
        .map(|d| near(d, first) || near(d, last))
        .collect();
    path.iter()
        .filter(|c| dofs.iter().zip(&ends).any(|(d, e)| !e && near(d, c)))
        .count()
}

/// Draw-backs tried at each share of the way: steps of this (m) ...
pub const DRAW_BACK_STEP_M: f64 = 0.01;
/// ... up to this (m).
pub const DRAW_BACK_MAX_M: f64 = 0.4;
/// What a route's profile is raised by when a step of it is not free (m).
const PAD_M: f64 = 0.01;

/// The figure as it follows its hands: the DOFs that move them and which of those every hand
/// shares (the trunk's).
#[derive(Clone, Copy)]
struct Arms<'a> {
    problem: &'a Problem,
    dofs: &'a [DofId],
    shared: &'a [bool],
}

/// What the route's search shares: the checker, the DOFs that move the hands, the hands and
/// where each starts and ends, the body's place and the two end postures.
struct Lead<'a> {
    checker: &'a Checker<'a>,
    arms: Arms<'a>,
    hands: &'a [LinkId],
    ends: Vec<((Vec3, Quat), (Vec3, Quat))>,
    body: Vec3,
    /// Straight back, the way loads are drawn.
    back: Vec3,
    start: &'a Config,
    goal: &'a Config,
}

impl Lead<'_> {
    /// Hand `h`'s tip at share `f` of the straight way, drawn back by `d`.
    fn point(&self, h: usize, f: f64, d: f64) -> Vec3 {
        let ((a, _), (b, _)) = self.ends[h];
        if (b - a).length() < STILL_M {
            return a;
        }
        // Straight back along the figure's facing, no nearer the body than its root's plane.
        let p = a + (b - a) * f;
        let ahead = (p - self.body).dot(self.back * -1.0).max(0.0);
        p + self.back * d.min(ahead)
    }

    /// The posture at share `f`, draw-back `d`, followed from `from`.
    fn at(&self, from: &Config, f: f64, d: f64, data: &mut KinematicsData) -> Option<Config> {
        let mut line = self.start.clone();
        line.set_between(self.start, self.goal, f);
        let targets: Vec<(LinkId, Vec3, Quat)> = (0..self.hands.len())
            .map(|h| {
                let ((_, qa), (_, qb)) = self.ends[h];
                (self.hands[h], self.point(h, f, d), qa.slerp(qb, f))
            })
            .collect();
        track(&self.arms, STYLES[0], 0.0, from, &line, &targets, data)
    }

    /// For each of the `n + 1` shares of the way, the least free draw-back: `(f, d)`. `None`
    /// when a share has none.
    fn least_draw_backs(&self, n: usize, data: &mut KinematicsData) -> Option<Vec<(f64, f64)>> {
        let m = (DRAW_BACK_MAX_M / DRAW_BACK_STEP_M).round() as usize;
        // The postures of the last share, one per draw-back (None: not reached).
        let mut row: Vec<Option<Config>> = vec![None; m + 1];
        row[0] = Some(self.start.clone());
        for j in 1..=m {
            let seed = row[j - 1].clone()?;
            row[j] = self.at(&seed, 0.0, j as f64 * DRAW_BACK_STEP_M, data);
            if row[j].is_none() {
                break;
            }
        }
        let mut least = vec![(0.0, 0.0)];
        let mut rng = ChaCha8Rng::seed_from_u64(0x9a11_bac4);
        for k in 1..=n {
            let f = k as f64 / n as f64;
            let mut next: Vec<Option<Config>> = vec![None; m + 1];
            let mut found = None;
            for j in 0..=m {
                let seed = row[j]
                    .as_ref()
                    .or(if j > 0 { next[j - 1].as_ref() } else { None });
                let Some(seed) = seed else { continue };
                let d = j as f64 * DRAW_BACK_STEP_M;
                next[j] = self.at(&seed.clone(), f, d, data);
                if found.is_none() {
                    if let Some(c) = &next[j] {
                        if self.checker.free(c) {
                            found = Some(d);
                        }
                    }
                }
            }
            // None free: the reached postures nudged at random and followed back, the least
            // draw-back first.
            if found.is_none() {
                found = (0..=m).find_map(|j| {
                    let c = next[j].clone()?;
                    let d = j as f64 * DRAW_BACK_STEP_M;
                    let t = (0..GRID_NUDGES).find_map(|_| {
                        let t = self.at(&nudged(&self.arms, &c, &mut rng), f, d, data)?;
                        self.checker.free(&t).then_some(t)
                    })?;
                    next[j] = Some(t);
                    Some(d)
                });
            }
            least.push((f, found?));
            row = next;
        }
        // Between two shares the need can change from none to the most (a load rising clear of
        // a shelf's edge): each share is given the most of its own and its neighbours'. The ends
        // need none.
        let dilated: Vec<(f64, f64)> = (0..least.len())
            .map(|k| {
                let lo = k.saturating_sub(1);
                let hi = (k + 1).min(least.len() - 1);
                let d = least[lo..=hi].iter().map(|x| x.1).fold(0.0, f64::max);
                (least[k].0, if k == 0 || k == n { 0.0 } else { d })
            })
            .collect();
        Some(dilated)
    }

    /// Hand `h`'s route along `profile` (`(f, draw-back)` corners).
    fn hand_route(&self, h: usize, profile: &[(f64, f64)]) -> HandRoute {
        let ((_, from), (_, to)) = self.ends[h];
        let mut points: Vec<Vec3> = profile.iter().map(|(f, d)| self.point(h, *f, *d)).collect();
        points.dedup_by(|x, y| (*x - *y).length() < 1e-9);
        HandRoute {
            link: self.hands[h],
            points,
            from,
            to,
        }
    }
}

/// The taut string over `least` (`(f, d)`, f rising from 0 to 1) raised by `pad` inside: the
/// upper concave hull of the points, its ends at draw-back 0. Returns its corners.
fn taut(least: &[(f64, f64)], pad: f64) -> Vec<(f64, f64)> {
    let n = least.len();
    let pts: Vec<(f64, f64)> = least
        .iter()
        .enumerate()
        .map(|(i, &(f, d))| {
            if i == 0 || i + 1 == n || d <= 0.0 {
                (f, d)
            } else {
                (f, d + pad)
            }
        })
        .collect();
    // Monotone chain, upper hull: keep right turns only.
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for p in pts {
        while hull.len() >= 2 {
            let (o, a) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            let cross = (a.0 - o.0) * (p.1 - o.1) - (a.1 - o.1) * (p.0 - o.0);
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(p);
    }
    hull
}

/// The postures that follow `routes` from `start` to `goal`, each free and each step free; `None`
/// at the first that is not, or that does not reach its targets.
fn follow(
    checker: &Checker,
    arms: &Arms,
    slack: f64,
    routes: &[HandRoute],
    start: &Config,
    goal: &Config,
    data: &mut KinematicsData,
) -> Option<Vec<Config>> {
    let longest = routes.iter().map(HandRoute::length).fold(0.0, f64::max);
    let n = ((longest / STEP_M).ceil() as usize).max(2);
    let mut path = vec![start.clone()];
    let mut c = start.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(0x9a11_bac4);
    for k in 1..n {
        let f = k as f64 / n as f64;
        let mut line = start.clone();
        line.set_between(start, goal, f);
        let targets: Vec<(LinkId, Vec3, Quat)> = routes
            .iter()
            .map(|r| {
                let (p, q) = r.at(f);
                (r.link, p, q)
            })
            .collect();
        // The first style whose posture and step are free.
        let prev = &path[path.len() - 1];
        let free = |t: &Config| checker.free(t) && checker.segment_free(prev, t);
        let c_next = STYLES.iter().find_map(|style| {
            let t = track(arms, *style, slack, &c, &line, &targets, data)?;
            free(&t).then_some(t)
        });
        // Failing those, the posture before nudged at random (seeded) and followed back to the
        // hands' targets: another posture of the figure's self-motion that holds the hands there.
        c = match c_next {
            Some(t) => t,
            None => (0..NUDGES).find_map(|_| {
                let seed = nudged(arms, &c, &mut rng);
                let t = track(arms, STYLES[0], slack, &seed, &line, &targets, data)?;
                free(&t).then_some(t)
            })?,
        };
        path.push(c.clone());
    }
    if !checker.segment_free(&path[path.len() - 1], goal) {
        return None;
    }
    path.push(goal.clone());
    Some(path)
}

/// Damped-least-squares steps from `from` until the hands reach `targets` (tip point, and
/// orientation to within `slack` rad: inside it the orientation rows drop out, beyond it only
/// the excess is corrected), the DOFs not needed for them pulled towards `line`; the other DOFs
/// and the root as in `line`. `None` when the targets are not reached within the steps.
fn track(
    arms: &Arms,
    style: Style,
    slack: f64,
    from: &Config,
    line: &Config,
    targets: &[(LinkId, Vec3, Quat)],
    data: &mut KinematicsData,
) -> Option<Config> {
    let Arms {
        problem,
        dofs,
        shared,
    } = *arms;
    let fig = &problem.figure;
    let mut c = line.clone();
    for d in dofs {
        c.q[d.index()] = from.q[d.index()];
    }
    let (rows, n) = (6 * targets.len(), dofs.len());
    let mut jac = DMatrix::zeros(rows, n);
    let mut e = DVector::zeros(rows);
    let mut col = vec![Vec3::ZERO; fig.dof_count()];
    for step in 0..30 {
        forward_kinematics(fig, &c.root.transform(), &c.q, data);
        let (mut pos, mut ori) = (0.0f64, 0.0f64);
        for (h, (l, p, q)) in targets.iter().enumerate() {
            let t = data.world_from_link[l.index()];
            let tip = t.transform_point(fig.link(*l).tip_m);
            let dp = *p - tip;
            let mut r = *q * t.rotation.inverse();
            if r.w < 0.0 {
                r = -r;
            }
            let w = r.to_scaled_axis();
            (pos, ori) = (pos.max(dp.length()), ori.max(w.length()));
            // Within the slack the orientation is free (its rows drop out, so the pulls may turn
            // it); beyond, only the excess is corrected.
            let within = w.length() <= slack;
            let w = if within {
                Vec3::ZERO
            } else {
                w * ((w.length() - slack) / w.length())
            };
            let w = w * ORIENTATION_WEIGHT_M;
            for (i, v) in [dp.x, dp.y, dp.z, w.x, w.y, w.z].into_iter().enumerate() {
                e[6 * h + i] = v;
            }
            point_jacobian(fig, data, *l, tip, &mut col);
            for (k, d) in dofs.iter().enumerate() {
                let v = col[d.index()];
                (jac[(6 * h, k)], jac[(6 * h + 1, k)], jac[(6 * h + 2, k)]) = (v.x, v.y, v.z);
            }
            rotation_jacobian(fig, data, *l, &mut col);
            let kw = if within { 0.0 } else { ORIENTATION_WEIGHT_M };
            for (k, d) in dofs.iter().enumerate() {
                let v = col[d.index()] * kw;
                (
                    jac[(6 * h + 3, k)],
                    jac[(6 * h + 4, k)],
                    jac[(6 * h + 5, k)],
                ) = (v.x, v.y, v.z);
            }
        }
        let pull = DVector::from_iterator(
            n,
            dofs.iter().map(|d| {
                let i = d.index();
                style.line_pull * (line.q[i] - c.q[i])
                    + 1.0 * limit_push(fig.dof(*d), c.q[i], f64::NAN)
            }),
        );
        if step > 0 && pos <= TOLERANCE.0 && ori <= TOLERANCE.1 + slack {
            return Some(c);
        }
        // Weighted least squares: the trunk's columns scaled by its weight, and every DOF's by
        // how far it is from the ends of its range within the comfort margin (a joint near a
        // limit moves little while others can move instead); the step scaled by them again.
        let weight: Vec<f64> = dofs
            .iter()
            .zip(shared)
            .map(|(d, sh)| {
                let dof = fig.dof(*d);
                let m = COMFORT_MARGIN_RAD.min(0.25 * (dof.upper_rad - dof.lower_rad));
                let room = (c.q[d.index()] - dof.lower_rad).min(dof.upper_rad - c.q[d.index()]);
                let near = (room / m).clamp(0.05, 1.0);
                near * if *sh { style.trunk } else { 1.0 }
            })
            .collect();
        for (k, w) in weight.iter().enumerate() {
            jac.column_mut(k).scale_mut(*w);
        }
        // DOFs held at a limit by the step are taken out of it and the step solved again
        // (a clamping loop), so that the others take up their share.
        let mut held = vec![false; n];
        let mut dq = DVector::zeros(n);
        for _ in 0..3 {
            for (k, h) in held.iter().enumerate() {
                if *h {
                    jac.column_mut(k).fill(0.0);
                }
            }
            let lambda = 0.01;
            let jjt = &jac * jac.transpose() + DMatrix::identity(rows, rows) * (lambda * lambda);
            let chol = jjt.cholesky()?;
            let mut pull = pull.clone();
            for (k, h) in held.iter().enumerate() {
                if *h {
                    pull[k] = 0.0;
                }
            }
            dq = jac.transpose() * chol.solve(&e);
            dq += &pull - jac.transpose() * chol.solve(&(&jac * &pull));
            let mut more = false;
            for (k, d) in dofs.iter().enumerate() {
                let dof = fig.dof(*d);
                let x = c.q[d.index()];
                let out = (x <= dof.lower_rad + 1e-9 && dq[k] < 0.0)
                    || (x >= dof.upper_rad - 1e-9 && dq[k] > 0.0);
                if out && !held[k] {
                    held[k] = true;
                    more = true;
                }
            }
            if !more {
                break;
            }
        }
        for (k, w) in weight.iter().enumerate() {
            dq[k] *= w;
        }
        let largest = dq.amax();
        if largest > 0.1 {
            dq *= 0.1 / largest;
        }
        for (k, d) in dofs.iter().enumerate() {
            let dof = fig.dof(*d);
            let x = &mut c.q[d.index()];
            *x = (*x + dq[k]).clamp(dof.lower_rad, dof.upper_rad);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::taut;

    /// The taut string lies on or above every point, is concave, starts and ends at 0, and
    /// keeps only the corners it needs.
    #[test]
    fn the_taut_profile_is_the_least_concave_one_above_the_needs() {
        let least = [
            (0.0, 0.0),
            (0.2, 0.0),
            (0.4, 0.12),
            (0.6, 0.14),
            (0.8, 0.14),
            (0.9, 0.02),
            (1.0, 0.0),
        ];
        let hull = taut(&least, 0.0);
        assert_eq!(
            hull,
            vec![
                (0.0, 0.0),
                (0.4, 0.12),
                (0.6, 0.14),
                (0.8, 0.14),
                (1.0, 0.0)
            ]
        );
        let at = |f: f64| {
            let w = hull
                .windows(2)
                .find(|w| w[0].0 <= f && f <= w[1].0)
                .expect("the hull spans 0 to 1");
            w[0].1 + (w[1].1 - w[0].1) * (f - w[0].0) / (w[1].0 - w[0].0)
        };
        for (f, d) in least {
            assert!(at(f) >= d - 1e-12, "{f}: {} < {d}", at(f));
        }
        for w in hull.windows(3) {
            let s1 = (w[1].1 - w[0].1) / (w[1].0 - w[0].0);
            let s2 = (w[2].1 - w[1].1) / (w[2].0 - w[1].0);
            assert!(s2 <= s1 + 1e-12, "not concave at {:?}", w[1]);
        }
        // Padding raises the inner points that need a draw-back, not the ends.
        let padded = taut(&least, 0.01);
        assert_eq!(padded[0], (0.0, 0.0));
        assert_eq!(padded[padded.len() - 1], (1.0, 0.0));
        assert!((padded[2].1 - 0.15).abs() < 1e-12, "{padded:?}");
        // Nothing needed: the straight way.
        assert_eq!(
            taut(&[(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)], 0.01),
            vec![(0.0, 0.0), (1.0, 0.0)]
        );
    }
}
