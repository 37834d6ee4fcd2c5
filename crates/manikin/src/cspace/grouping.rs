//! Branches and Cspace groups (report sections 3 and 5; DESIGN 5).
//!
//! Entry points: [`BranchSpec`] (a grouping as a task states it), [`default_grouping`] (the
//! human's, or one derived from any figure's tree), [`Grouping::build`], [`Grouping`],
//! [`Branch`], [`Group`].
//!
//! A branch is a chain of DOFs from a branching link to a leaf; a Cspace group is a run of 1 to
//! [`MAX_GROUP_DOFS`] consecutive DOFs of one branch, listed proximal first. A group *moves* the
//! links whose pose depends on its DOFs and on no later planned group: the links it carries up
//! to the next group of its branch, plus any branch that is not planned and so rides rigidly on
//! it (DESIGN 5). Links that no planned group moves ride on the root and move only with the
//! planar path.

use serde::Serialize;
use thiserror::Error;

use crate::ids::{BranchId, DofId, GroupId, LinkId};
use crate::model::Figure;

/// The most DOFs one Cspace group may hold (DESIGN 5: 1 to 4).
pub const MAX_GROUP_DOFS: usize = 4;

/// A branch as a task states it: a name and its groups of DOF names, proximal first.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchSpec {
    /// Branch name (`arm_l`).
    pub name: String,
    /// Groups, each a list of DOF names.
    pub groups: Vec<Vec<String>>,
}

/// A Cspace group.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Group {
    /// `branch.index` name, for messages (`arm_l.2`).
    pub name: String,
    /// The branch it belongs to.
    pub branch: BranchId,
    /// Its DOFs, proximal first.
    pub dofs: Vec<DofId>,
    /// The links it moves (see the module docs); empty for groups of unplanned branches.
    pub moved_links: Vec<LinkId>,
}

/// A branch: its groups in order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Branch {
    /// Branch name.
    pub name: String,
    /// Its groups, proximal first.
    pub groups: Vec<GroupId>,
    /// Whether the plan moves it (its DOFs change, or the task lists it).
    pub planned: bool,
}

/// The grouping of a figure's DOFs, and the order in which branches are planned.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Grouping {
    /// Every branch, as listed.
    pub branches: Vec<Branch>,
    /// Every group.
    pub groups: Vec<Group>,
    /// The planned branches in planning order (depth first: b0 first).
    pub order: Vec<BranchId>,
    /// For each link, the planned group that moves it (`None`: it rides on the root).
    pub link_owner: Vec<Option<GroupId>>,
}

/// Why a grouping is not usable.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GroupingError {
    /// A DOF name that is not the figure's.
    #[error("branch `{branch}` names DOF `{dof}`, which the figure does not have")]
    UnknownDof {
        /// The branch.
        branch: String,
        /// The name given.
        dof: String,
    },
    /// A DOF in two groups.
    #[error("DOF `{dof}` is in two groups (`{first}` and `{second}`)")]
    DofTwice {
        /// The DOF.
        dof: String,
        /// First group.
        first: String,
        /// Second group.
        second: String,
    },
    /// A group with no DOF or too many.
    #[error("group `{group}` has {count} DOFs; a Cspace group has 1 to {MAX_GROUP_DOFS}")]
    GroupSize {
        /// The group.
        group: String,
        /// How many it has.
        count: usize,
    },
    /// DOFs of a branch that are not on one chain, proximal first.
    #[error("in branch `{branch}`, DOF `{later}` does not lie distal to `{earlier}`; a branch lists the DOFs of one chain, proximal first")]
    NotAChain {
        /// The branch.
        branch: String,
        /// The earlier DOF.
        earlier: String,
        /// The later DOF.
        later: String,
    },
    /// An order naming a branch that does not exist.
    #[error("the planning order names branch `{0}`, which the grouping does not have")]
    UnknownBranch(String),
    /// Two branches of one name.
    #[error("two branches are named `{0}`")]
    DuplicateBranch(String),
}

impl Grouping {
    /// Builds the grouping. `order`: branch names to plan, in order (`None`: every branch with a
    /// DOF for which `changes` is true, in the listed order).
    pub fn build(
        figure: &Figure,
        specs: &[BranchSpec],
        order: Option<&[String]>,
        changes: &dyn Fn(DofId) -> bool,
    ) -> Result<Grouping, GroupingError> {
        let mut branches = Vec::new();
        let mut groups: Vec<Group> = Vec::new();
        let mut owner_of_dof: Vec<Option<GroupId>> = vec![None; figure.dof_count()];
        for (bi, spec) in specs.iter().enumerate() {
            if specs[..bi].iter().any(|s| s.name == spec.name) {
                return Err(GroupingError::DuplicateBranch(spec.name.clone()));
            }
            let mut ids = Vec::new();
            let mut prev: Option<DofId> = None;
            for (gi, names) in spec.groups.iter().enumerate() {
                let gname = format!("{}.{}", spec.name, gi + 1);
                if names.is_empty() || names.len() > MAX_GROUP_DOFS {
                    return Err(GroupingError::GroupSize {
                        group: gname,
                        count: names.len(),
                    });
                }
                let gid = GroupId::from_index(groups.len());
                let mut dofs = Vec::new();
                for n in names {
                    let d = figure
                        .dof_by_name(n)
                        .ok_or_else(|| GroupingError::UnknownDof {
                            branch: spec.name.clone(),
                            dof: n.clone(),
                        })?;
                    if let Some(g) = owner_of_dof[d.index()] {
                        return Err(GroupingError::DofTwice {
                            dof: n.clone(),
                            first: groups[g.index()].name.clone(),
                            second: gname,
                        });
                    }
                    if let Some(p) = prev {
                        // `d` must lie distal to `p`: every link `d` moves is moved by `p`.
                        let child = figure.joint(figure.dof(d).joint).child;
                        if p >= d || !figure.dof_moves_link(p, child) {
                            return Err(GroupingError::NotAChain {
                                branch: spec.name.clone(),
                                earlier: figure.dof(p).name.clone(),
                                later: n.clone(),
                            });
                        }
                    }
                    prev = Some(d);
                    owner_of_dof[d.index()] = Some(gid);
                    dofs.push(d);
                }
                groups.push(Group {
                    name: gname,
                    branch: BranchId::from_index(bi),
                    dofs,
                    moved_links: Vec::new(),
                });
                ids.push(gid);
            }
            branches.push(Branch {
                name: spec.name.clone(),
                groups: ids,
                planned: false,
            });
        }
        let order = plan_order(&branches, &groups, order, changes)?;
        for b in &order {
            branches[b.index()].planned = true;
        }
        let link_owner = link_owners(figure, &branches, &mut groups, &owner_of_dof);
        Ok(Grouping {
            branches,
            groups,
            order,
            link_owner,
        })
    }

    /// The group of that id.
    pub fn group(&self, id: GroupId) -> &Group {
        &self.groups[id.index()]
    }

    /// The planned groups in planning order.
    pub fn planned_groups(&self) -> Vec<GroupId> {
        self.order
            .iter()
            .flat_map(|b| self.branches[b.index()].groups.iter().copied())
            .collect()
    }
}

/// The default grouping of `figure`: [`human_grouping`] for the default human (every one of its
/// DOF names present), else one derived from the tree by [`tree_grouping`].
pub fn default_grouping(figure: &Figure) -> Vec<BranchSpec> {
    let human = human_grouping();
    let all_named = human
        .iter()
        .flat_map(|b| b.groups.iter().flatten())
        .all(|n| figure.dof_by_name(n).is_some());
    if figure.name() == "human" && all_named {
        human
    } else {
        tree_grouping(figure)
    }
}

/// A grouping of any figure from its tree (DESIGN 5): branch b0 runs from the root to the first
/// link with more than one child; every other branch from a branching link's child to the next
/// branching link or a leaf, in depth-first order; each joint's DOFs form one group (split into
/// runs of at most [`MAX_GROUP_DOFS`]), and consecutive one-DOF joints pair up into two-DOF
/// groups (a robot's shoulder of three one-DOF joints plans as the human's two- and three-DOF
/// groups do, rather than as a chain of one-DOF groups, each fixed along the path of the one
/// before it, that a reach through an opening rarely gets through). Branches are named after
/// their first link.
pub fn tree_grouping(figure: &Figure) -> Vec<BranchSpec> {
    let links = figure.links();
    let mut children: Vec<Vec<LinkId>> = vec![Vec::new(); links.len()];
    for (i, l) in links.iter().enumerate() {
        if let Some(p) = l.parent {
            children[p.index()].push(LinkId::from_index(i));
        }
    }
    let groups_of = |link: LinkId| -> Vec<Vec<String>> {
        let Some(j) = figure.link(link).joint else {
            return Vec::new();
        };
        figure
            .joint(j)
            .dofs
            .chunks(MAX_GROUP_DOFS)
            .map(|c| c.iter().map(|d| figure.dof(*d).name.clone()).collect())
            .collect()
    };
    let mut out = Vec::new();
    // Each entry: the first link of a branch; a branch follows single children.
    let mut stack = vec![figure.root()];
    while let Some(first) = stack.pop() {
        let mut groups: Vec<Vec<String>> = Vec::new();
        let mut cur = first;
        loop {
            for g in groups_of(cur) {
                match groups.last_mut() {
                    Some(last) if last.len() == 1 && g.len() == 1 => last.extend(g),
                    _ => groups.push(g),
                }
            }
            match children[cur.index()].as_slice() {
                [only] => cur = *only,
                many => {
                    stack.extend(many.iter().rev().copied());
                    break;
                }
            }
        }
        if !groups.is_empty() {
            out.push(BranchSpec {
                name: figure.link(first).name.clone(),
                groups,
            });
        }
    }
    out
}

/// The default grouping of the human (DESIGN 5): branch b0 the torso (the pelvis's own DOFs of
/// the free root, then the spine), then arms, head and legs; arm = clavicle 2 | shoulder 3 |
/// elbow 1 + forearm 1 | wrist 2.
pub fn human_grouping() -> Vec<BranchSpec> {
    let g = |groups: &[&[&str]]| {
        groups
            .iter()
            .map(|x| x.iter().map(|s| s.to_string()).collect())
            .collect()
    };
    let mut v = vec![BranchSpec {
        name: "torso".into(),
        groups: g(&[
            &["pelvis_forward", "pelvis_height", "pelvis_tilt"],
            &["lumbar_flexion", "lumbar_lateral", "lumbar_rotation"],
            &["thoracic_flexion", "thoracic_lateral", "thoracic_rotation"],
        ]),
    }];
    for s in ["l", "r"] {
        let names: Vec<Vec<String>> = vec![
            vec![
                format!("clavicle_{s}_elevation"),
                format!("clavicle_{s}_protraction"),
            ],
            vec![
                format!("shoulder_{s}_flexion"),
                format!("shoulder_{s}_abduction"),
                format!("shoulder_{s}_rotation"),
            ],
            vec![
                format!("elbow_{s}_flexion"),
                format!("forearm_{s}_pronation"),
            ],
            vec![format!("wrist_{s}_flexion"), format!("wrist_{s}_deviation")],
        ];
        v.push(BranchSpec {
            name: format!("arm_{s}"),
            groups: names,
        });
    }
    v.push(BranchSpec {
        name: "head".into(),
        groups: g(&[&["neck_flexion", "neck_lateral", "neck_rotation"]]),
    });
    for s in ["l", "r"] {
        v.push(BranchSpec {
            name: format!("leg_{s}"),
            groups: vec![
                vec![
                    format!("hip_{s}_flexion"),
                    format!("hip_{s}_abduction"),
                    format!("hip_{s}_rotation"),
                ],
                vec![
                    format!("knee_{s}_flexion"),
                    format!("ankle_{s}_dorsiflexion"),
                    format!("ankle_{s}_inversion"),
                ],
            ],
        });
    }
    v
}

/// The branches to plan, in order: `order`'s names, or every branch with a DOF for which
/// `changes` is true, in the listed order.
fn plan_order(
    branches: &[Branch],
    groups: &[Group],
    order: Option<&[String]>,
    changes: &dyn Fn(DofId) -> bool,
) -> Result<Vec<BranchId>, GroupingError> {
    Ok(match order {
        Some(names) => names
            .iter()
            .map(|n| {
                branches
                    .iter()
                    .position(|b| &b.name == n)
                    .map(BranchId::from_index)
                    .ok_or_else(|| GroupingError::UnknownBranch(n.clone()))
            })
            .collect::<Result<_, _>>()?,
        None => branches
            .iter()
            .enumerate()
            .filter(|(_, b)| {
                b.groups
                    .iter()
                    .any(|g| groups[g.index()].dofs.iter().any(|d| changes(*d)))
            })
            .map(|(i, _)| BranchId::from_index(i))
            .collect(),
    })
}

/// Each link's owner, the planned group of the most distal planned DOF on its chain, and
/// each group's moved links.
fn link_owners(
    figure: &Figure,
    branches: &[Branch],
    groups: &mut [Group],
    owner_of_dof: &[Option<GroupId>],
) -> Vec<Option<GroupId>> {
    let mut link_owner = vec![None; figure.links().len()];
    for (li, owner) in link_owner.iter_mut().enumerate() {
        let l = LinkId::from_index(li);
        *owner = figure
            .chain_dofs(l)
            .iter()
            .rev()
            .filter_map(|d| owner_of_dof[d.index()])
            .find(|g| branches[groups[g.index()].branch.index()].planned);
        if let Some(g) = *owner {
            groups[g.index()].moved_links.push(l);
        }
    }
    link_owner
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{build_human, BodyParameters};

    #[test]
    fn default_human_grouping_covers_every_dof_once() {
        let fig = build_human(&BodyParameters::default()).expect("human");
        let g = Grouping::build(&fig, &human_grouping(), None, &|_| true).expect("grouping");
        let total: usize = g.groups.iter().map(|x| x.dofs.len()).sum();
        assert_eq!(total, fig.dof_count());
        // every link but the root has an owner when everything is planned
        assert!(g.link_owner.iter().skip(1).all(Option::is_some));
        // the shoulder group moves the upper arm only
        let sh = g
            .groups
            .iter()
            .find(|x| x.name == "arm_l.2")
            .expect("group");
        let names: Vec<_> = sh
            .moved_links
            .iter()
            .map(|l| fig.link(*l).name.as_str())
            .collect();
        assert_eq!(names, ["upper_arm_l"]);
    }

    #[test]
    fn unplanned_branches_ride_on_their_parent_group() {
        let fig = build_human(&BodyParameters::default()).expect("human");
        let order = vec!["torso".to_string(), "arm_l".to_string()];
        let g =
            Grouping::build(&fig, &human_grouping(), Some(&order), &|_| false).expect("grouping");
        let thoracic = g
            .groups
            .iter()
            .find(|x| x.name == "torso.3")
            .expect("group");
        let names: Vec<_> = thoracic
            .moved_links
            .iter()
            .map(|l| fig.link(*l).name.as_str())
            .collect();
        // the head and the right arm are not planned: they ride on the thorax
        assert!(
            names.contains(&"head") && names.contains(&"hand_r") && !names.contains(&"hand_l"),
            "{names:?}"
        );
    }

    #[test]
    fn bad_groupings_are_refused() {
        let fig = build_human(&BodyParameters::default()).expect("human");
        let spec = |groups: Vec<Vec<&str>>| {
            vec![BranchSpec {
                name: "arm".into(),
                groups: groups
                    .into_iter()
                    .map(|g| g.into_iter().map(String::from).collect())
                    .collect(),
            }]
        };
        let e = Grouping::build(
            &fig,
            &spec(vec![vec!["elbow_l_flexion"], vec!["shoulder_l_flexion"]]),
            None,
            &|_| true,
        );
        assert!(matches!(e, Err(GroupingError::NotAChain { .. })), "{e:?}");
        let e = Grouping::build(&fig, &spec(vec![vec!["nope"]]), None, &|_| true);
        assert!(matches!(e, Err(GroupingError::UnknownDof { .. })), "{e:?}");
        let e = Grouping::build(
            &fig,
            &spec(vec![vec!["elbow_l_flexion"], vec!["elbow_l_flexion"]]),
            None,
            &|_| true,
        );
        assert!(matches!(e, Err(GroupingError::DofTwice { .. })), "{e:?}");
    }
}
