//! The free-cell rule of one planning stage (DESIGN 6): which links and held objects are checked,
//! against what, with which margin.
//!
//! Entry point: [`Stage`]. The links a stage moves are checked against the scene and against
//! every link whose pose is known at that stage (links of groups planned before, and links that
//! ride on the root), allowed pairs excepted. Links of groups not planned yet are ignored, as the
//! report does. A held object is checked once its holder is moved or known.
//!
//! Look-ahead (our addition to the report, which names the weakness in its section 13): the
//! links of later groups of the same branch, at their projected values, and what they hold, are
//! checked against the scene too, but only to steer the search: a cell where they hit is still
//! free, but paths through it cost `lookahead_weight` times more per unit length. Without it an
//! arm's shoulder group, blind to the forearm and hand, happily picks paths that leave the later
//! groups no way through an opening or past a shelf; forbidding such cells instead makes early
//! groups infeasible, since the projected distal posture is only a guess.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use super::chain::Config;
use crate::collision::{CollisionWorld, Held};
use crate::ids::LinkId;
use crate::kinematics::KinematicsData;
use crate::model::Figure;

/// One stage's collision rule.
pub struct Stage<'a> {
    /// The figure.
    pub figure: &'a Figure,
    /// The collision world (with held objects attached).
    pub world: &'a CollisionWorld,
    /// Links this stage moves.
    pub moved: Vec<LinkId>,
    /// Links whose pose is known and that this stage does not move.
    pub known: Vec<LinkId>,
    /// Whether moved links are checked against each other and the known links.
    pub self_collision: bool,
    /// Links of later groups of the same branch (checked against the scene for the look-ahead
    /// cost only).
    pub lookahead: Vec<LinkId>,
    /// The extra cost per unit path length where a look-ahead link hits the scene.
    pub lookahead_weight: f64,
    /// Links of the next group of the branch that must not touch the scene (nor what they hold)
    /// at their projected values: the strict look-ahead, the last resort of a branch.
    pub lookahead_strict: Vec<LinkId>,
    /// Exact collision queries issued (for the statistics).
    pub checks: AtomicU64,
    /// The strength rule, when strength limits or steers this stage.
    pub strength: Option<StageStrength<'a>>,
}

/// The strength rule of a stage (report 11.2; DESIGN 9): which DOFs' torques count (the group's
/// own and every DOF proximal to the links it moves: their loads change as it moves), and how.
pub struct StageStrength<'a> {
    /// The task's strength settings (capacities, loads, weights, enforcement).
    pub settings: &'a crate::task::StrengthSettings,
    /// DOFs whose required torque is checked and costed.
    pub dofs: Vec<crate::ids::DofId>,
    /// The group's own DOFs (the work term).
    pub group_dofs: Vec<crate::ids::DofId>,
    /// Per DOF of the figure: cells rejected because it was over capacity.
    pub rejected: Vec<AtomicU64>,
}

/// Torque (N m) that makes the work and fatigue rates 1.
pub const TORQUE_SCALE_NM: f64 = 100.0;

impl StageStrength<'_> {
    /// A rule for `dofs`, with the group's own `group_dofs`.
    pub fn new<'s>(
        settings: &'s crate::task::StrengthSettings,
        figure: &Figure,
        dofs: Vec<crate::ids::DofId>,
        group_dofs: Vec<crate::ids::DofId>,
    ) -> StageStrength<'s> {
        StageStrength {
            settings,
            dofs,
            group_dofs,
            rejected: (0..figure.dof_count()).map(|_| AtomicU64::new(0)).collect(),
        }
    }

    /// Runs `f` with the required torques of the posture in `data`, computed into this thread's
    /// buffer (the free-cell tests allocate nothing).
    fn with_torques<R>(
        &self,
        figure: &Figure,
        data: &KinematicsData,
        f: impl FnOnce(&[f64]) -> R,
    ) -> R {
        TORQUES.with(|cell| {
            let mut tau = cell.borrow_mut();
            tau.resize(figure.dof_count(), 0.0);
            crate::strength::required_torque(figure, data, &self.settings.loads, &mut tau);
            f(&tau)
        })
    }

    /// The first checked DOF over its capacity at angles `q`: `(dof, required, capacity)`.
    pub fn over_capacity(
        &self,
        figure: &Figure,
        q: &[f64],
        data: &KinematicsData,
    ) -> Option<(crate::ids::DofId, f64, f64)> {
        self.with_torques(figure, data, |tau| {
            self.settings.model.first_over(&self.dofs, q, tau)
        })
    }

    /// The strength cost rate at angles `q` (report 11.2; DESIGN 9), a cost per unit path length
    /// at the point, so that the search minimizes path length plus the integrals:
    /// * comfort: the mean utilization `|tau| / capacity` of the checked DOFs with data. The
    ///   report's comfort term integrates the *available* torque, a benefit to maximize; we
    ///   minimize its cost form, the utilization, which is the same preference;
    /// * fatigue: the norm of their torques, over [`TORQUE_SCALE_NM`] (the integral of `||tau|| du`);
    /// * work: the norm of the group's own torques, over [`TORQUE_SCALE_NM`]: `|tau . dq| / |dq|`
    ///   is at most that, so the integral of `|tau . dq|` is bounded by it (a rate cannot see the
    ///   direction of the step);
    ///
    /// each times its weight from the task.
    pub fn rate(&self, figure: &Figure, q: &[f64], data: &KinematicsData) -> f64 {
        let s = self.settings;
        if s.comfort_weight == 0.0 && s.fatigue_weight == 0.0 && s.work_weight == 0.0 {
            return 0.0;
        }
        self.with_torques(figure, data, |tau| {
            let (mut sum, mut n) = (0.0, 0);
            for d in &self.dofs {
                if let Some(u) = s.model.utilization(*d, q[d.index()], tau[d.index()]) {
                    sum += u;
                    n += 1;
                }
            }
            let comfort = if n > 0 { sum / n as f64 } else { 0.0 };
            let norm = |ds: &[crate::ids::DofId]| {
                ds.iter()
                    .map(|d| tau[d.index()].powi(2))
                    .sum::<f64>()
                    .sqrt()
                    / TORQUE_SCALE_NM
            };
            s.comfort_weight * comfort
                + s.fatigue_weight * norm(&self.dofs)
                + s.work_weight * norm(&self.group_dofs)
        })
    }
}

thread_local! {
    static SCRATCH: RefCell<Option<(Config, KinematicsData)>> = const { RefCell::new(None) };
    static TORQUES: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` with this thread's scratch configuration and kinematics workspace for `figure`
/// (made on first use, from `like`; reused after, so the free-cell tests allocate nothing).
/// The configuration holds whatever the last test left: `f` sets what it needs.
pub fn with_scratch<R>(
    figure: &Figure,
    like: &Config,
    f: impl FnOnce(&mut Config, &mut KinematicsData) -> R,
) -> R {
    SCRATCH.with(|cell| {
        let mut slot = cell.borrow_mut();
        let fits = matches!(&*slot, Some((c, d))
            if c.q.len() == like.q.len() && d.world_from_link.len() == figure.links().len());
        if !fits {
            *slot = Some((like.clone(), KinematicsData::new(figure)));
        }
        match slot.as_mut() {
            Some((c, d)) => f(c, d),
            None => f(&mut like.clone(), &mut KinematicsData::new(figure)),
        }
    })
}

impl Stage<'_> {
    /// Exact collision queries issued so far.
    pub fn checks(&self) -> u64 {
        self.checks.load(Ordering::Relaxed)
    }

    fn held(&self) -> Vec<&Held> {
        self.world
            .held()
            .iter()
            .filter(|h| self.moved.contains(&h.link) || self.known.contains(&h.link))
            .collect()
    }

    /// The look-ahead cost rate of the posture in `data`: `lookahead_weight` when a look-ahead
    /// link, or an object it holds, touches the scene; else 0.
    pub fn lookahead_rate(&self, data: &KinematicsData) -> f64 {
        let mut n = 0u64;
        let hit = self.touch_scene(&self.lookahead, data, &mut n);
        self.checks.fetch_add(n, Ordering::Relaxed);
        if hit {
            self.lookahead_weight
        } else {
            0.0
        }
    }

    /// Whether any of `links`, or an object one of them holds, touches the scene (margin 0);
    /// counts the queries in `n`.
    fn touch_scene(&self, links: &[LinkId], data: &KinematicsData, n: &mut u64) -> bool {
        for &l in links {
            *n += 1;
            if self
                .world
                .link_hits_scene(l, &data.world_from_link[l.index()], 0.0)
                .is_some()
            {
                return true;
            }
        }
        self.world
            .held()
            .iter()
            .filter(|h| links.contains(&h.link))
            .any(|h| {
                *n += 1;
                self.world.held_hits(h, data, true, &[], &[], 0.0)
            })
    }

    /// Whether the posture `q`, `data` is free, strength included: with enforcement on, no
    /// checked DOF may be over its capacity (the rejecting DOF is counted).
    pub fn free_with_strength(&self, q: &[f64], data: &KinematicsData, margin: f64) -> bool {
        if !self.free(data, margin) {
            return false;
        }
        match &self.strength {
            Some(st) if st.settings.enforce => match st.over_capacity(self.figure, q, data) {
                Some((d, _, _)) => {
                    st.rejected[d.index()].fetch_add(1, Ordering::Relaxed);
                    false
                }
                None => true,
            },
            _ => true,
        }
    }

    /// Whether the posture in `data` is free at this stage with clearance `margin`.
    pub fn free(&self, data: &KinematicsData, margin: f64) -> bool {
        let mut n = 0u64;
        let ok = self.free_counted(data, margin, &mut n);
        self.checks.fetch_add(n, Ordering::Relaxed);
        ok
    }

    fn free_counted(&self, data: &KinematicsData, margin: f64, n: &mut u64) -> bool {
        if self.touch_scene(&self.lookahead_strict, data, n) {
            return false;
        }
        for &l in &self.moved {
            *n += 1;
            if self
                .world
                .link_hits_scene(l, &data.world_from_link[l.index()], margin)
                .is_some()
            {
                return false;
            }
        }
        if self.self_collision {
            for (i, &a) in self.moved.iter().enumerate() {
                let pa = &data.world_from_link[a.index()];
                for &b in self.moved[i + 1..].iter().chain(&self.known) {
                    if self.figure.is_allowed_pair(a, b) {
                        continue;
                    }
                    *n += 1;
                    if self
                        .world
                        .links_hit(a, pa, b, &data.world_from_link[b.index()], margin)
                    {
                        return false;
                    }
                }
            }
        }
        let held = self.held();
        let links: Vec<LinkId> = self.moved.iter().chain(&self.known).copied().collect();
        for h in &held {
            *n += 1;
            let hit = if self.moved.contains(&h.link) {
                // Moved with this stage: against the scene, the links, the other held objects.
                self.world.held_hits(h, data, true, &links, &held, margin)
            } else {
                // On a known link: against the moved links only; its way through the scene was
                // settled when its holder was planned.
                self.world
                    .held_hits(h, data, false, &self.moved, &[], margin)
            };
            if hit {
                return false;
            }
        }
        true
    }
}
