//! Which link pairs of a figure may touch: the collision geometry's rule, not the kinematic
//! tree's (DESIGN 6).
//!
//! Entry point: [`AllowedPairs::for_figure`]. Adjacent links (a link and its parent) share a
//! joint, and their shapes overlap there by construction: they are allowed. So are pairs that
//! touch in the figure's `rest` posture, where it has one: a figure standing at rest must not
//! count as in collision with itself. For the default human the rest posture has no contact but
//! adjacent ones (a test keeps it so), so its allowed pairs are exactly the adjacent links.

use crate::geometry::GeometryError;
use crate::ids::LinkId;
use crate::kinematics::{forward_kinematics, KinematicsData};
use crate::model::Figure;
use crate::scene::Scene;

use super::{Body, CollisionWorld};

/// A symmetric table of the link pairs allowed to touch.
#[derive(Clone, Debug, PartialEq)]
pub struct AllowedPairs {
    n: usize,
    table: Vec<bool>,
}

impl AllowedPairs {
    /// Each link with itself and with its parent.
    pub fn adjacent(figure: &Figure) -> AllowedPairs {
        let n = figure.links().len();
        let mut p = AllowedPairs {
            n,
            table: vec![false; n * n],
        };
        for (i, l) in figure.links().iter().enumerate() {
            let me = LinkId::from_index(i);
            p.allow(me, me);
            if let Some(parent) = l.parent {
                p.allow(me, parent);
            }
        }
        p
    }

    /// The adjacent pairs, and the pairs touching in the figure's `rest` posture (standing at
    /// the origin), if it has one.
    pub fn for_figure(figure: &Figure) -> Result<AllowedPairs, GeometryError> {
        let mut pairs = AllowedPairs::adjacent(figure);
        if let Some(rest) = figure.posture("rest") {
            let world = CollisionWorld::with_allowed(figure, &Scene::default(), pairs.clone())?;
            let mut data = KinematicsData::new(figure);
            let root = figure.standing_root(0.0, 0.0, 0.0);
            forward_kinematics(figure, &root.transform(), &rest.q, &mut data);
            for c in world.contacts(figure, &data, 0.0) {
                if let (Body::Link(a), Body::Link(b)) = (c.a, c.b) {
                    pairs.allow(a, b);
                }
            }
        }
        Ok(pairs)
    }

    /// Allows `a` and `b` to touch.
    pub fn allow(&mut self, a: LinkId, b: LinkId) {
        self.table[a.index() * self.n + b.index()] = true;
        self.table[b.index() * self.n + a.index()] = true;
    }

    /// Whether `a` and `b` may touch.
    pub fn allows(&self, a: LinkId, b: LinkId) -> bool {
        self.table[a.index() * self.n + b.index()]
    }

    /// The allowed pairs of distinct links, each once, lower id first.
    pub fn pairs(&self) -> Vec<(LinkId, LinkId)> {
        let mut out = Vec::new();
        for i in 0..self.n {
            for j in i + 1..self.n {
                if self.table[i * self.n + j] {
                    out.push((LinkId::from_index(i), LinkId::from_index(j)));
                }
            }
        }
        out
    }
}
