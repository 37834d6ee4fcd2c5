//! `manikin check`: is a task's start and goal valid, and if not, why.
//!
//! Entry point: [`check`], returning a [`CheckReport`] (serializable: the CLI prints it as a
//! table or as JSON). A configuration is valid when every DOF is within its limits, no link or
//! held object overlaps an obstacle, the floor (feet excepted) or a link it may not touch, and,
//! for a goal given by link targets, inverse kinematics reached them. Clearance below the
//! task's margin is reported as a warning: the configuration is still valid.

use serde::Serialize;

use crate::collision::{Body, CollisionWorld};
use crate::cspace::Config;
use crate::ids::LinkId;
use crate::kinematics::{forward_kinematics, KinematicsData};
use crate::model::Figure;
use crate::planner::Problem;
use crate::task::{EndIk, Task};

/// The figure, summarized.
#[derive(Clone, Debug, Serialize)]
pub struct FigureSummary {
    /// Model name.
    pub model: String,
    /// Number of links.
    pub links: usize,
    /// Number of DOFs (the root's planar pose not counted; the free root's counted).
    pub dofs: usize,
    /// Of those, the free root's (the pelvis's own: forward, height, tilt), and whether they
    /// may move (something holds the figure up).
    pub root_dofs: usize,
    /// See `root_dofs`.
    pub root_free: bool,
    /// Stature (m).
    pub stature_m: f64,
    /// Body mass (kg).
    pub mass_kg: f64,
    /// Sex.
    pub sex: String,
    /// Link names, in order.
    pub link_names: Vec<String>,
    /// DOF names with limits (deg).
    pub dof_table: Vec<DofSummary>,
    /// Pairs of links allowed to touch.
    pub allowed_pairs: Vec<[String; 2]>,
}

/// One DOF: its limits in degrees for a joint's turn, in metres for a prismatic DOF (the
/// pelvis's own shift and height), the other pair `null`.
#[derive(Clone, Debug, Serialize)]
pub struct DofSummary {
    /// Name.
    pub name: String,
    /// Lower limit (deg; `null` for a prismatic DOF).
    pub lower_deg: Option<f64>,
    /// Upper limit (deg; `null` for a prismatic DOF).
    pub upper_deg: Option<f64>,
    /// Lower limit (m) of a prismatic DOF.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lower_m: Option<f64>,
    /// Upper limit (m) of a prismatic DOF.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upper_m: Option<f64>,
}

/// One scene object.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectSummary {
    /// Name.
    pub name: String,
    /// Shape kind.
    pub shape: String,
    /// Whether a hand may hold it.
    pub holdable: bool,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Position (m).
    pub position_m: [f64; 3],
}

/// One Cspace group.
#[derive(Clone, Debug, Serialize)]
pub struct GroupSummary {
    /// `branch.k`.
    pub name: String,
    /// Its DOFs.
    pub dofs: Vec<String>,
    /// The links it moves.
    pub moved_links: Vec<String>,
}

/// One branch.
#[derive(Clone, Debug, Serialize)]
pub struct BranchSummary {
    /// Name.
    pub name: String,
    /// Whether the plan moves it.
    pub planned: bool,
    /// Whether a hold solves its DOFs (a held hand or foot: not planned, it follows).
    pub held: bool,
    /// Number of DOFs.
    pub dof_count: usize,
    /// Its groups.
    pub groups: Vec<GroupSummary>,
}

/// A DOF outside its limits.
#[derive(Clone, Debug, Serialize)]
pub struct LimitViolation {
    /// The DOF.
    pub dof: String,
    /// Its value (deg).
    pub value_deg: f64,
    /// Lower limit (deg).
    pub lower_deg: f64,
    /// Upper limit (deg).
    pub upper_deg: f64,
    /// How far outside (deg).
    pub by_deg: f64,
}

/// Two bodies in contact or near it.
#[derive(Clone, Debug, Serialize)]
pub struct ContactReport {
    /// First body (a link or a held object).
    pub a: String,
    /// Second body (an obstacle, the floor, a link).
    pub b: String,
    /// Distance (m); 0 when overlapping.
    pub distance_m: f64,
}

/// What inverse kinematics found for the goal's targets.
#[derive(Clone, Debug, Serialize)]
pub struct IkReport {
    /// Targets reached within tolerance.
    pub converged: bool,
    /// A reached posture free of collision was found.
    pub collision_free: bool,
    /// Largest position residual (m).
    pub position_error_m: f64,
    /// Largest orientation residual (rad).
    pub orientation_error_rad: f64,
    /// Attempts made.
    pub attempts: usize,
    /// The target links.
    pub links: Vec<String>,
}

/// The start or the goal.
#[derive(Clone, Debug, Serialize)]
pub struct EndReport {
    /// Valid: within limits, free of collision, targets reached.
    pub valid: bool,
    /// Root position (m) and heading (deg).
    pub root: [f64; 3],
    /// DOFs outside their limits.
    pub limit_violations: Vec<LimitViolation>,
    /// Overlapping pairs.
    pub contacts: Vec<ContactReport>,
    /// Smallest clearance to anything the figure may not touch (m).
    pub min_clearance_m: f64,
    /// The pair with the smallest clearance.
    pub nearest: Option<ContactReport>,
    /// Clearance is below the task's margin (a warning).
    pub below_margin: bool,
    /// The goal's inverse kinematics, if it has targets.
    pub ik: Option<IkReport>,
    /// The held hands and feet not on their holds here (their links' names).
    pub holds_not_kept: Vec<String>,
    /// Each problem, as a sentence.
    pub problems: Vec<String>,
}

/// Everything `manikin check` says about a task.
#[derive(Clone, Debug, Serialize)]
pub struct CheckReport {
    /// Task name.
    pub task: String,
    /// Description.
    pub description: String,
    /// The task file.
    pub file: String,
    /// Start and goal both valid.
    pub valid: bool,
    /// The figure.
    pub figure: FigureSummary,
    /// The scene's objects.
    pub objects: Vec<ObjectSummary>,
    /// The floor height, if there is a floor (m).
    pub floor_m: Option<f64>,
    /// Branches and groups.
    pub branches: Vec<BranchSummary>,
    /// Planned branches, in order.
    pub order: Vec<String>,
    /// DOFs of the planned branches.
    pub planned_dofs: usize,
    /// DOFs whose value differs between start and goal.
    pub moving_dofs: usize,
    /// Held objects: (object, link).
    pub holds: Vec<[String; 2]>,
    /// The hands and feet held in the world: `(link, where its held point is, whether its
    /// orientation is held too)`.
    pub held_in_world: Vec<(String, [f64; 3], bool)>,
    /// The task's clearance margin (m).
    pub clearance_m: f64,
    /// The start.
    pub start: EndReport,
    /// The goal (a sequence's: its last move's end).
    pub goal: EndReport,
    /// A sequence's moves (`[[moves]]`), in order; empty for a task of one move.
    pub moves: Vec<MoveCheck>,
}

/// One move of a sequence.
#[derive(Clone, Debug, Serialize)]
pub struct MoveCheck {
    /// Its name.
    pub name: String,
    /// The limb it takes to a new hold (`None`: a torso move).
    pub limb: Option<String>,
    /// The limbs holding during it.
    pub holding: Vec<String>,
    /// Where it ends.
    pub end: EndReport,
}

fn clearance(
    problem: &Problem,
    world: &CollisionWorld,
    data: &KinematicsData,
) -> (f64, Option<ContactReport>) {
    let fig: &Figure = &problem.figure;
    let mut best = (f64::INFINITY, None);
    let n = fig.links().len();
    for i in 0..n {
        let l = LinkId::from_index(i);
        let (d, b) = world.link_clearance(l, &data.world_from_link[i]);
        if let Some(b) = b {
            if d < best.0 {
                best = (
                    d,
                    Some(ContactReport {
                        a: fig.link(l).name.clone(),
                        b: problem.body_name(b),
                        distance_m: d,
                    }),
                );
            }
        }
    }
    let contacts = world.contacts(fig, data, f64::INFINITY);
    for c in contacts {
        if let (Body::Link(_), Body::Link(_)) = (c.a, c.b) {
            if c.distance_m < best.0 {
                best = (
                    c.distance_m,
                    Some(ContactReport {
                        a: problem.body_name(c.a),
                        b: problem.body_name(c.b),
                        distance_m: c.distance_m,
                    }),
                );
            }
        }
    }
    best
}

/// The report on configuration `c` of `problem` (its start or goal, `what`), with the
/// inverse kinematics that found it, against the task's clearance `margin_m`.
fn end_report(
    problem: &Problem,
    margin_m: f64,
    c: &Config,
    ik: Option<&EndIk>,
    what: &str,
) -> EndReport {
    let world = problem.world();
    let fig = &problem.figure;
    let mut problems = Vec::new();
    let limit_violations: Vec<LimitViolation> = fig
        .limit_violations(&c.q)
        .into_iter()
        .map(|(d, v, by)| {
            let dof = fig.dof(d);
            let lv = LimitViolation {
                dof: dof.name.clone(),
                value_deg: v.to_degrees(),
                lower_deg: dof.lower_rad.to_degrees(),
                upper_deg: dof.upper_rad.to_degrees(),
                by_deg: by.to_degrees(),
            };
            problems.push(format!(
                "{what}: `{}` is {:.2} deg, {:.2} deg outside its limits [{:.1}, {:.1}] deg",
                lv.dof, lv.value_deg, lv.by_deg, lv.lower_deg, lv.upper_deg
            ));
            lv
        })
        .collect();
    let mut data = KinematicsData::new(fig);
    forward_kinematics(fig, &c.root.transform(), &c.q, &mut data);
    let contacts: Vec<ContactReport> = world
        .contacts(fig, &data, 0.0)
        .into_iter()
        .map(|k| {
            let r = ContactReport {
                a: problem.body_name(k.a),
                b: problem.body_name(k.b),
                distance_m: k.distance_m,
            };
            problems.push(format!("{what}: `{}` touches `{}`", r.a, r.b));
            r
        })
        .collect();
    let (min_clearance_m, nearest) = clearance(problem, world, &data);
    let limb_holds = &problem.limb_holds;
    let holds_not_kept: Vec<String> = limb_holds
        .holds
        .iter()
        .zip(limb_holds.residuals(&data))
        .filter(|(_, (dp, dr))| {
            *dp > crate::holds::HOLD_TOLERANCE_M || *dr > crate::holds::HOLD_TOLERANCE_RAD
        })
        .map(|(h, (dp, dr))| {
            let name = fig.link(h.link).name.clone();
            problems.push(format!(
                "{what}: the hold of `{name}` cannot be kept: its held point is {:.1} mm (and \
                 {:.1} deg) from its place",
                dp * 1000.0,
                dr.to_degrees()
            ));
            name
        })
        .collect();
    let ik = ik.map(|g| {
        let r = &g.result;
        if !r.converged {
            // "Out of reach" only where it is shown: a target beyond its chain's longest reach
            // from the root; otherwise the solver did not find a posture, and says so.
            let root = c.root.transform();
            let beyond = g.targets.iter().find_map(|t| {
                let reach = crate::kinematics::chain_reach(fig, t.link, t.point_local);
                let d = crate::kinematics::root_distance(fig, &root, t.position);
                (d > reach).then(|| (fig.link(t.link).name.clone(), d, reach))
            });
            let closest = format!(
                "the closest posture found is {:.3} m (and {:.1} deg) away after {} attempts",
                r.position_error_m,
                r.orientation_error_rad.to_degrees(),
                r.attempts
            );
            problems.push(match beyond {
                Some((link, d, reach)) => format!(
                    "{what}: the link targets are out of reach: `{link}`'s target is {d:.3} m from the root (where the pelvis can come nearest), and its chain reaches {reach:.3} m at most; {closest}"
                ),
                None => format!(
                    "{what}: no posture found that reaches the link targets (they are within the chains' reach, but the solver did not converge): {closest}"
                ),
            });
        } else if !r.accepted {
            problems.push(format!(
                "{what}: the targets are reachable, but every posture found that reaches them is in collision"
            ));
        }
        IkReport {
            converged: r.converged,
            collision_free: r.accepted,
            position_error_m: r.position_error_m,
            orientation_error_rad: r.orientation_error_rad,
            attempts: r.attempts,
            links: g.targets.iter().map(|t| fig.link(t.link).name.clone()).collect(),
        }
    });
    let valid = problems.is_empty();
    EndReport {
        valid,
        root: [c.root.x_m, c.root.y_m, c.root.heading_rad.to_degrees()],
        limit_violations,
        contacts,
        below_margin: min_clearance_m < margin_m,
        min_clearance_m,
        nearest,
        ik,
        holds_not_kept,
        problems,
    }
}

/// Checks a task's start and goal.
pub fn check(task: &Task) -> CheckReport {
    let problem = &task.problem;
    let fig = &problem.figure;
    let branches = branch_summaries(problem);
    let planned_dofs = branches
        .iter()
        .filter(|b| b.planned)
        .map(|b| b.dof_count)
        .sum();
    let moving_dofs = problem
        .start
        .q
        .iter()
        .zip(&problem.goal.q)
        .filter(|(a, b)| (*a - *b).abs() > 1e-9)
        .count();
    let margin = task.settings.clearance_m;
    let start = end_report(
        problem,
        margin,
        &problem.start,
        task.start_ik.as_ref(),
        "start",
    );
    let moves: Vec<MoveCheck> = task
        .moves
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let p = &m.planned.problem;
            let what = format!("move {} (`{}`)", k + 1, m.planned.name);
            MoveCheck {
                name: m.planned.name.clone(),
                limb: m.planned.limb.clone(),
                holding: p
                    .limb_holds
                    .holds
                    .iter()
                    .map(|h| fig.link(h.link).name.clone())
                    .collect(),
                end: end_report(p, margin, &p.goal, m.goal_ik.as_ref(), &what),
            }
        })
        .collect();
    let goal = match (task.moves.last(), moves.last()) {
        (Some(_), Some(m)) => m.end.clone(),
        _ => end_report(
            problem,
            margin,
            &problem.goal,
            task.goal_ik.as_ref(),
            "goal",
        ),
    };
    CheckReport {
        task: task.name.clone(),
        description: task.description.clone(),
        file: task.file.clone(),
        valid: start.valid && goal.valid && moves.iter().all(|m| m.end.valid),
        figure: figure_summary(problem),
        objects: problem
            .scene
            .objects
            .iter()
            .map(|o| ObjectSummary {
                name: o.name.clone(),
                shape: o.shape.kind().into(),
                holdable: o.holdable,
                mass_kg: o.mass_kg,
                position_m: o.world_from_object.translation.to_array(),
            })
            .collect(),
        floor_m: problem.scene.floor.as_ref().map(|f| f.height_m),
        order: problem
            .grouping
            .order
            .iter()
            .map(|b| problem.grouping.branches[b.index()].name.clone())
            .collect(),
        branches,
        planned_dofs,
        moving_dofs,
        holds: problem
            .holds
            .iter()
            .map(|h| {
                [
                    problem.scene.object(h.object).name.clone(),
                    fig.link(h.link).name.clone(),
                ]
            })
            .collect(),
        held_in_world: problem
            .limb_holds
            .holds
            .iter()
            .map(|h| {
                (
                    fig.link(h.link).name.clone(),
                    h.at.to_array(),
                    h.rotation.is_some(),
                )
            })
            .collect(),
        clearance_m: task.settings.clearance_m,
        start,
        goal,
        moves,
    }
}

/// The branches of the problem's grouping, with their groups' DOFs and moved links by name.
fn branch_summaries(problem: &Problem) -> Vec<BranchSummary> {
    let fig = &problem.figure;
    let names = |ls: &[LinkId]| {
        ls.iter()
            .map(|l| fig.link(*l).name.clone())
            .collect::<Vec<_>>()
    };
    problem
        .grouping
        .branches
        .iter()
        .map(|b| {
            let groups: Vec<GroupSummary> = b
                .groups
                .iter()
                .map(|g| {
                    let g = problem.grouping.group(*g);
                    GroupSummary {
                        name: g.name.clone(),
                        dofs: g.dofs.iter().map(|d| fig.dof(*d).name.clone()).collect(),
                        moved_links: names(&g.moved_links),
                    }
                })
                .collect();
            let held = b.groups.iter().any(|g| {
                problem
                    .grouping
                    .group(*g)
                    .dofs
                    .iter()
                    .any(|d| problem.limb_holds.is_held(*d))
            });
            BranchSummary {
                name: b.name.clone(),
                planned: b.planned,
                held,
                dof_count: groups.iter().map(|g| g.dofs.len()).sum(),
                groups,
            }
        })
        .collect()
}

/// The figure: its body, links, DOF ranges and the link pairs allowed to touch.
fn figure_summary(problem: &Problem) -> FigureSummary {
    let fig = &problem.figure;
    let body = fig.body().copied().unwrap_or_default();
    FigureSummary {
        model: fig.name().to_string(),
        links: fig.links().len(),
        dofs: fig.dof_count(),
        root_dofs: fig.root_dofs().len(),
        root_free: fig.root_dofs().iter().any(|d| !fig.dof(*d).is_fixed()),
        stature_m: body.stature_m,
        mass_kg: fig.mass_kg(),
        sex: match body.sex {
            crate::model::Sex::Male => "male".into(),
            crate::model::Sex::Female => "female".into(),
        },
        link_names: fig.links().iter().map(|l| l.name.clone()).collect(),
        dof_table: fig
            .dofs()
            .iter()
            .map(|d| {
                let metres = matches!(d.kind, crate::model::DofKind::Prismatic);
                let deg = |v: f64| (!metres).then(|| v.to_degrees());
                let m = |v: f64| metres.then_some(v);
                DofSummary {
                    name: d.name.clone(),
                    lower_deg: deg(d.lower_rad),
                    upper_deg: deg(d.upper_rad),
                    lower_m: m(d.lower_rad),
                    upper_m: m(d.upper_rad),
                }
            })
            .collect(),
        allowed_pairs: problem
            .world()
            .allowed()
            .pairs()
            .into_iter()
            .map(|(a, b)| [fig.link(a).name.clone(), fig.link(b).name.clone()])
            .collect(),
    }
}
