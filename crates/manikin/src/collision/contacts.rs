//! Every contact of a posture, with its distance: what the verification and `check` report.

use super::pair::{aabb_of, dist, hit};
use super::{Body, CollisionWorld, Contact};
use crate::geometry::{Collider, Transform};
use crate::ids::LinkId;
use crate::kinematics::KinematicsData;
use crate::model::Figure;

impl CollisionWorld {
    /// Every contact closer than `margin` in the posture of `data`: links against the scene,
    /// links against links (allowed pairs excluded), held objects against the scene
    /// and against links other than their holder.
    pub fn contacts(&self, figure: &Figure, data: &KinematicsData, margin: f64) -> Vec<Contact> {
        let mut out = Vec::new();
        let n = figure.links().len();
        for i in 0..n {
            let l = LinkId::from_index(i);
            let p = &data.world_from_link[i];
            if let Some(b) = self.link_hits_scene(l, p, margin) {
                let d = self.body_distance(&self.links[i], p, b);
                out.push(Contact {
                    a: Body::Link(l),
                    b,
                    distance_m: d,
                });
            }
            for j in i + 1..n {
                let m = LinkId::from_index(j);
                if self.allowed.allows(l, m) {
                    continue;
                }
                if self.links_hit(l, p, m, &data.world_from_link[j], margin) {
                    let d = self.links[i]
                        .iter()
                        .flat_map(|x| self.links[j].iter().map(move |y| (x, y)))
                        .map(|(x, y)| dist(p, x, &data.world_from_link[j], y))
                        .fold(f64::INFINITY, f64::min);
                    out.push(Contact {
                        a: Body::Link(l),
                        b: Body::Link(m),
                        distance_m: d,
                    });
                }
            }
        }
        for h in &self.held {
            let pose = data.world_from_link[h.link.index()] * h.link_from_object;
            let o = &self.objects[h.object.index()];
            let cs = std::slice::from_ref(&o.collider);
            let ob = std::slice::from_ref(&self.object_bounds[h.object.index()]);
            if let Some(b) =
                self.shapes_hit_scene(cs, ob, &pose, None, Some(h.object.index()), margin, 0.0)
            {
                out.push(Contact {
                    a: Body::Object(h.object),
                    b,
                    distance_m: self.body_distance(cs, &pose, b),
                });
            }
            for i in 0..n {
                if i == h.link.index() {
                    continue;
                }
                let lp = &data.world_from_link[i];
                if self.links[i]
                    .iter()
                    .any(|c| hit(lp, c, &pose, &o.collider, margin))
                {
                    let d = self.links[i]
                        .iter()
                        .map(|c| dist(lp, c, &pose, &o.collider))
                        .fold(f64::INFINITY, f64::min);
                    out.push(Contact {
                        a: Body::Object(h.object),
                        b: Body::Link(LinkId::from_index(i)),
                        distance_m: d,
                    });
                }
            }
        }
        out
    }

    /// Whether the posture in `data` has a contact closer than `margin`: whether
    /// [`CollisionWorld::contacts`] would find one, by the same rule, stopping at the first
    /// (the validity check of a posture, as samplers and the batch API ask it).
    pub fn posture_hits(&self, figure: &Figure, data: &KinematicsData, margin: f64) -> bool {
        let n = figure.links().len();
        for i in 0..n {
            let (l, p) = (LinkId::from_index(i), &data.world_from_link[i]);
            if self.link_hits_scene(l, p, margin).is_some() {
                return true;
            }
            for j in i + 1..n {
                let m = LinkId::from_index(j);
                if !self.allowed.allows(l, m)
                    && self.links_hit(l, p, m, &data.world_from_link[j], margin)
                {
                    return true;
                }
            }
        }
        self.held.iter().any(|h| {
            let pose = data.world_from_link[h.link.index()] * h.link_from_object;
            let links = (0..n)
                .filter(|i| *i != h.link.index())
                .map(LinkId::from_index);
            self.held_hits_scene_at(h, &pose, margin)
                || links.into_iter().any(|l| {
                    let o = &self.objects[h.object.index()];
                    self.links[l.index()].iter().any(|c| {
                        hit(
                            &data.world_from_link[l.index()],
                            c,
                            &pose,
                            &o.collider,
                            margin,
                        )
                    })
                })
        })
    }

    /// The clearance of the posture in `data`: the least exact distance between two bodies
    /// that may not touch (a link and the scene or the floor it may not touch, two links not
    /// allowed to touch, a held object and the scene or a link other than its holder); 0 where
    /// two touch or overlap, `inf` with nothing to meet.
    pub fn posture_clearance(&self, figure: &Figure, data: &KinematicsData) -> f64 {
        let n = figure.links().len();
        let mut best = f64::INFINITY;
        for i in 0..n {
            let (l, p) = (LinkId::from_index(i), &data.world_from_link[i]);
            best = best.min(self.link_clearance(l, p).0);
            for j in i + 1..n {
                let m = LinkId::from_index(j);
                if self.allowed.allows(l, m) {
                    continue;
                }
                let pm = &data.world_from_link[j];
                // Pairs whose bounding spheres are farther apart than the best so far are not
                // queried: their distance is at least the spheres' gap.
                let ((sa, ra), (sb, rb)) = (self.link_spheres[i], self.link_spheres[j]);
                if (p.transform_point(sa) - pm.transform_point(sb)).length() - ra - rb >= best {
                    continue;
                }
                for x in &self.links[i] {
                    for y in &self.links[j] {
                        best = best.min(dist(p, x, pm, y));
                    }
                }
            }
        }
        for h in &self.held {
            let pose = data.world_from_link[h.link.index()] * h.link_from_object;
            let o = &self.objects[h.object.index()];
            for (k, other) in self.objects.iter().enumerate() {
                if k != h.object.index() && !self.is_held(k) {
                    best = best.min(dist(
                        &pose,
                        &o.collider,
                        &other.world_from_object,
                        &other.collider,
                    ));
                }
            }
            let cs = std::slice::from_ref(&o.collider);
            if self.floor.is_some() {
                best = best.min(self.body_distance(cs, &pose, Body::Floor));
            }
            for i in (0..n).filter(|i| *i != h.link.index()) {
                for c in &self.links[i] {
                    best = best.min(dist(&data.world_from_link[i], c, &pose, &o.collider));
                }
            }
        }
        best.max(0.0)
    }

    fn body_distance(&self, cs: &[Collider], pose: &Transform, b: Body) -> f64 {
        match b {
            Body::Object(o) => {
                let o = &self.objects[o.index()];
                cs.iter()
                    .map(|c| dist(pose, c, &o.world_from_object, &o.collider))
                    .fold(f64::INFINITY, f64::min)
            }
            Body::Floor => {
                let h = self.floor.as_ref().map_or(0.0, |f| f.0);
                aabb_of(pose, cs).map_or(f64::INFINITY, |bb| (bb.mins.z - h).max(0.0))
            }
            Body::Link(_) => f64::NAN,
        }
    }
}
