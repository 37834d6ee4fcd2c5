//! Collision and clearance queries of a figure against a scene and against itself (parry3d).
//!
//! Entry points: [`CollisionWorld`] (the scene's colliders behind a bounding-volume hierarchy,
//! the figure's colliders, the held objects, the [`AllowedPairs`]),
//! [`CollisionWorld::link_hits_scene`],
//! [`CollisionWorld::link_clearance`], [`CollisionWorld::contacts`],
//! [`shape_query`] (one exact query between two shapes, for tests against other libraries).
//!
//! "Hit with margin m" means the exact distance between the two shapes is below m (m = 0: they
//! overlap or touch). Culling: a link's world bounding box, grown by the margin, is tested
//! against the scene's BVH (parry's `Bvh`) and against the other link's box before any exact
//! query. The floor is a half-space kept outside the BVH.
//!
//! Every pair of shape kinds that can meet (link and link, link and object, held object and
//! object, link or object and the floor) is tried once when the world is built: a pair parry
//! has no exact query for is refused then ([`GeometryError::UnsupportedPair`], naming both
//! bodies), so no query answers "no contact" for want of an algorithm.

pub mod allowed;

pub use allowed::AllowedPairs;

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::{HalfSpace, Segment, SharedShape};
use serde::Serialize;

use crate::geometry::{Collider, GeometryError, Shape, Transform, Vec3};
use crate::ids::{LinkId, ObjectId};
use crate::kinematics::KinematicsData;
use crate::model::Figure;
use crate::scene::Scene;

/// One side of a contact.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
pub enum Body {
    /// A link of the figure.
    Link(LinkId),
    /// A scene object.
    Object(ObjectId),
    /// The floor.
    Floor,
}

/// Two bodies closer than the margin.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct Contact {
    /// First body (a link, or a held object).
    pub a: Body,
    /// Second body.
    pub b: Body,
    /// Their exact distance (m); 0 when they overlap.
    pub distance_m: f64,
}

#[derive(Clone)]
struct WorldObject {
    name: String,
    world_from_object: Transform,
    collider: Collider,
    /// `allowed[link]`: may this link touch the object?
    allowed: Vec<bool>,
}

/// An object held by a link: it moves with the link.
#[derive(Clone, Debug)]
pub struct Held {
    /// The object.
    pub object: ObjectId,
    /// The holding link.
    pub link: LinkId,
    /// The object's pose in the holding link's frame.
    pub link_from_object: Transform,
}

/// The figure's and the scene's colliders, ready for queries. Immutable and `Sync`.
#[derive(Clone)]
pub struct CollisionWorld {
    objects: Vec<WorldObject>,
    bvh: Bvh,
    /// The floor: its height, which links may touch it, and its half-space at that height.
    floor: Option<(f64, Vec<bool>, Collider)>,
    links: Vec<Vec<Collider>>,
    /// Per link, a sphere (centre in the link frame, radius) holding all its shapes: the cheap
    /// first test of link pairs.
    link_spheres: Vec<(Vec3, f64)>,
    link_names: Vec<String>,
    held: Vec<Held>,
    allowed: AllowedPairs,
}

impl std::fmt::Debug for CollisionWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CollisionWorld")
            .field("objects", &self.objects.len())
            .field("links", &self.links.len())
            .field("floor", &self.floor.as_ref().map(|x| x.0))
            .field("held", &self.held)
            .finish()
    }
}

/// A sphere holding every collider (centre in the owner's frame, radius).
fn bounding_sphere(colliders: &[Collider]) -> (Vec3, f64) {
    match aabb_of(&Transform::IDENTITY, colliders) {
        Some(b) => {
            let c = (b.mins + b.maxs) * 0.5;
            (c, (b.maxs - c).length())
        }
        None => (Vec3::ZERO, 0.0),
    }
}

fn world(t: &Transform, c: &Collider) -> Transform {
    *t * c.owner_from_shape
}

/// Distance-aware overlap test of two colliders at world poses: true when closer than `margin`.
fn hit(pa: &Transform, a: &Collider, pb: &Transform, b: &Collider, margin: f64) -> bool {
    let (wa, wb) = (world(pa, a), world(pb, b));
    // Capsule against capsule (most figure pairs): the segments' closest points, exactly, with
    // parry's segment routine instead of the general GJK.
    if let (Some(ca), Some(cb)) = (a.shape.as_capsule(), b.shape.as_capsule()) {
        let (a0, a1) = (
            wa.transform_point(ca.segment.a),
            wa.transform_point(ca.segment.b),
        );
        let (b0, b1) = (
            wb.transform_point(cb.segment.a),
            wb.transform_point(cb.segment.b),
        );
        let (la, lb) = query::details::closest_points_segment_segment_with_locations_nD(
            (&a0, &a1),
            (&b0, &b1),
        );
        let pa = Segment::new(a0, a1).point_at(&la);
        let pb = Segment::new(b0, b1).point_at(&lb);
        let reach = ca.radius + cb.radius + margin.max(0.0);
        return (pa - pb).length_squared() <= reach * reach;
    }
    // Every pair that can meet was found answerable when the world was built
    // (`CollisionWorld::check_pairs`); were one not, it would count as a contact, never as none.
    if margin <= 0.0 {
        return query::intersection_test(&wa, &*a.shape, &wb, &*b.shape)
            .map(|r| r.intersecting)
            .unwrap_or(true);
    }
    match query::closest_points(&wa, &*a.shape, &wb, &*b.shape, margin) {
        Ok(ClosestPoints::Intersecting) | Ok(ClosestPoints::WithinMargin(..)) | Err(_) => true,
        Ok(ClosestPoints::Disjoint) => false,
    }
}

fn dist(pa: &Transform, a: &Collider, pb: &Transform, b: &Collider) -> f64 {
    // Answerable by construction (see `hit`); 0, a contact, were it not.
    query::distance(&world(pa, a), &*a.shape, &world(pb, b), &*b.shape)
        .map(|d| d.distance)
        .unwrap_or(0.0)
}

/// Which exact query, if any, parry lacks for this pair of shapes.
fn missing_query(a: &Collider, b: &Collider) -> Option<&'static str> {
    let (pa, pb) = (
        Transform::IDENTITY,
        Transform::from_translation(Vec3::new(0.0, 0.0, 10.0)),
    );
    let (wa, wb) = (world(&pa, a), world(&pb, b));
    if query::intersection_test(&wa, &*a.shape, &wb, &*b.shape).is_err() {
        return Some("intersection");
    }
    if query::distance(&wa, &*a.shape, &wb, &*b.shape).is_err() {
        return Some("distance");
    }
    if query::closest_points(&wa, &*a.shape, &wb, &*b.shape, 0.01).is_err() {
        return Some("closest points");
    }
    None
}

fn aabb_of(t: &Transform, colliders: &[Collider]) -> Option<Aabb> {
    colliders
        .iter()
        .map(|c| c.shape.compute_aabb(&world(t, c)))
        .reduce(|a, b| a.merged(&b))
}

/// The colliders of each link of `figure`.
pub fn link_colliders(figure: &Figure) -> Result<Vec<Vec<Collider>>, GeometryError> {
    figure
        .links()
        .iter()
        .map(|l| l.shapes.iter().map(Shape::to_collider).collect())
        .collect()
}

fn shape_kind(c: &Collider) -> String {
    format!("{:?}", c.shape.shape_type()).to_lowercase()
}

impl CollisionWorld {
    /// Builds the colliders of `figure` and `scene`, with the figure's [`AllowedPairs`]. Names in
    /// `allowed_links` that are not links of the figure are ignored here (the task validation
    /// reports them). Refuses a pair of shapes that can meet and that parry cannot answer.
    pub fn new(figure: &Figure, scene: &Scene) -> Result<Self, GeometryError> {
        let allowed = AllowedPairs::for_figure(figure)?;
        Self::with_allowed(figure, scene, allowed)
    }

    /// [`CollisionWorld::new`] with these allowed pairs.
    pub fn with_allowed(
        figure: &Figure,
        scene: &Scene,
        allowed: AllowedPairs,
    ) -> Result<Self, GeometryError> {
        let links = link_colliders(figure)?;
        let n = figure.links().len();
        let allow = |names: &[String]| {
            let mut v = vec![false; n];
            for name in names {
                if let Some(l) = figure.link_by_name(name) {
                    v[l.index()] = true;
                }
            }
            v
        };
        let mut objects = Vec::new();
        for o in &scene.objects {
            objects.push(WorldObject {
                name: o.name.clone(),
                world_from_object: o.world_from_object,
                collider: o.shape.to_collider()?,
                allowed: allow(&o.allowed_links),
            });
        }
        let boxes: Vec<Aabb> = objects
            .iter()
            .map(|o| {
                o.collider
                    .shape
                    .compute_aabb(&world(&o.world_from_object, &o.collider))
            })
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &boxes);
        let floor = scene.floor.as_ref().map(|f| {
            let half = Collider {
                owner_from_shape: Transform::from_translation(Vec3::new(0.0, 0.0, f.height_m)),
                shape: SharedShape::new(HalfSpace::new(Vec3::Z)),
            };
            (f.height_m, allow(&f.allowed_links), half)
        });
        let link_spheres = links.iter().map(|c| bounding_sphere(c)).collect();
        let world = CollisionWorld {
            objects,
            bvh,
            floor,
            links,
            link_spheres,
            link_names: figure.links().iter().map(|l| l.name.clone()).collect(),
            held: Vec::new(),
            allowed,
        };
        world.check_pairs()?;
        Ok(world)
    }

    /// The same world with `held` objects attached to their links (their shapes checked
    /// against every shape they can meet).
    pub fn with_held(mut self, held: Vec<Held>) -> Result<Self, GeometryError> {
        self.held = held;
        self.check_pairs()?;
        Ok(self)
    }

    /// The pairs allowed to touch.
    pub fn allowed(&self) -> &AllowedPairs {
        &self.allowed
    }

    /// Every kind of shape pair that can meet has its exact queries, else the pair is named.
    /// Links meet links and objects; a held object meets objects, links and other held objects;
    /// the floor meets links and held objects. Each distinct pair of shape kinds is tried once.
    fn check_pairs(&self) -> Result<(), GeometryError> {
        let link_shapes = self
            .links
            .iter()
            .enumerate()
            .flat_map(|(i, cs)| cs.iter().map(move |c| (self.link_names[i].as_str(), c)));
        let object_shapes = self.objects.iter().map(|o| (o.name.as_str(), &o.collider));
        let held_shapes: Vec<(&str, &Collider)> = self
            .held
            .iter()
            .map(|h| {
                let o = &self.objects[h.object.index()];
                (o.name.as_str(), &o.collider)
            })
            .collect();
        let links: Vec<_> = link_shapes.collect();
        let objects: Vec<_> = object_shapes.collect();
        let floor_side: Vec<(&str, &Collider)> = match &self.floor {
            Some((_, _, floor)) => vec![("floor", floor)],
            None => Vec::new(),
        };
        type Named<'s> = [(&'s str, &'s Collider)];
        let meet: [(&Named, &Named); 5] = [
            (&links, &links),
            (&links, &objects),
            (&held_shapes, &objects),
            (&held_shapes, &links),
            (&floor_side, &links),
        ];
        let mut tried: Vec<(parry3d_f64::shape::ShapeType, parry3d_f64::shape::ShapeType)> =
            Vec::new();
        for (left, right) in meet
            .into_iter()
            .chain([(floor_side.as_slice(), held_shapes.as_slice())])
        {
            for (na, a) in left {
                for (nb, b) in right {
                    let key = (a.shape.shape_type(), b.shape.shape_type());
                    if tried.contains(&key) {
                        continue;
                    }
                    tried.push(key);
                    if let Some(query) = missing_query(a, b) {
                        return Err(GeometryError::UnsupportedPair(Box::new(
                            crate::geometry::UnsupportedPair {
                                a: na.to_string(),
                                a_kind: shape_kind(a),
                                b: nb.to_string(),
                                b_kind: shape_kind(b),
                                query,
                            },
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// The objects currently held.
    pub fn held(&self) -> &[Held] {
        &self.held
    }

    fn is_held(&self, o: usize) -> bool {
        self.held.iter().any(|h| h.object.index() == o)
    }

    /// The first scene body (object or floor) that colliders `colliders` at `pose` come closer
    /// to than `margin`; `link` selects which objects the shapes may touch (`None`: none may).
    fn shapes_hit_scene(
        &self,
        colliders: &[Collider],
        pose: &Transform,
        link: Option<LinkId>,
        skip_object: Option<usize>,
        margin: f64,
    ) -> Option<Body> {
        let aabb = aabb_of(pose, colliders)?.loosened(margin.max(0.0));
        if let Some((h, allowed, floor)) = &self.floor {
            let ok = link.is_some_and(|l| allowed[l.index()]);
            if !ok
                && aabb.mins.z < h + margin
                && colliders
                    .iter()
                    .any(|c| hit(pose, c, &Transform::IDENTITY, floor, margin))
            {
                return Some(Body::Floor);
            }
        }
        for i in self.bvh.intersect_aabb(&aabb) {
            let i = i as usize;
            let o = &self.objects[i];
            if Some(i) == skip_object
                || self.is_held(i)
                || link.is_some_and(|l| o.allowed[l.index()])
            {
                continue;
            }
            if colliders
                .iter()
                .any(|c| hit(pose, c, &o.world_from_object, &o.collider, margin))
            {
                return Some(Body::Object(ObjectId::from_index(i)));
            }
        }
        None
    }

    /// The first scene body that `link` at `world_from_link` comes closer to than `margin`.
    pub fn link_hits_scene(
        &self,
        link: LinkId,
        world_from_link: &Transform,
        margin: f64,
    ) -> Option<Body> {
        self.shapes_hit_scene(
            &self.links[link.index()],
            world_from_link,
            Some(link),
            None,
            margin,
        )
    }

    /// Whether links `a` and `b` at these poses come closer than `margin` (allowed pairs are
    /// not excluded here: the caller decides which pairs to test).
    pub fn links_hit(
        &self,
        a: LinkId,
        pa: &Transform,
        b: LinkId,
        pb: &Transform,
        margin: f64,
    ) -> bool {
        let (ca, cb) = (&self.links[a.index()], &self.links[b.index()]);
        let ((sa, ra), (sb, rb)) = (self.link_spheres[a.index()], self.link_spheres[b.index()]);
        if (pa.transform_point(sa) - pb.transform_point(sb)).length() > ra + rb + margin.max(0.0) {
            return false;
        }
        let (Some(ba), Some(bb)) = (aabb_of(pa, ca), aabb_of(pb, cb)) else {
            return false;
        };
        if !ba.loosened(margin.max(0.0)).intersects(&bb) {
            return false;
        }
        ca.iter()
            .any(|x| cb.iter().any(|y| hit(pa, x, pb, y, margin)))
    }

    /// The exact distance from `link` at `world_from_link` to the nearest scene body it may not
    /// touch, and that body; `(inf, None)` in an empty scene.
    pub fn link_clearance(&self, link: LinkId, world_from_link: &Transform) -> (f64, Option<Body>) {
        let cs = &self.links[link.index()];
        let mut best = (f64::INFINITY, None);
        for (i, o) in self.objects.iter().enumerate() {
            if self.is_held(i) || o.allowed[link.index()] {
                continue;
            }
            for c in cs {
                let d = dist(world_from_link, c, &o.world_from_object, &o.collider);
                if d < best.0 {
                    best = (d, Some(Body::Object(ObjectId::from_index(i))));
                }
            }
        }
        if let Some((h, allowed, _)) = &self.floor {
            if !allowed[link.index()] {
                if let Some(bb) = aabb_of(world_from_link, cs) {
                    // For convex shapes the lowest point of the box is the lowest point of the shape.
                    let d = (bb.mins.z - h).max(0.0);
                    if d < best.0 {
                        best = (d, Some(Body::Floor));
                    }
                }
            }
        }
        best
    }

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
            if let Some(b) = self.shapes_hit_scene(cs, &pose, None, Some(h.object.index()), margin)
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

    /// Whether held object `h`, with the figure at `data`, comes closer than `margin` to the scene
    /// (when `with_scene`), to any of `links` (its holder excepted), or to another of `others`
    /// (held objects).
    pub fn held_hits<'h>(
        &self,
        h: &Held,
        data: &KinematicsData,
        with_scene: bool,
        links: &[LinkId],
        others: impl IntoIterator<Item = &'h Held>,
        margin: f64,
    ) -> bool {
        let pose = self.held_pose(h, data);
        let o = &self.objects[h.object.index()];
        let cs = std::slice::from_ref(&o.collider);
        if with_scene
            && self
                .shapes_hit_scene(cs, &pose, None, Some(h.object.index()), margin)
                .is_some()
        {
            return true;
        }
        for l in links {
            if *l == h.link {
                continue;
            }
            let lp = &data.world_from_link[l.index()];
            if self.links[l.index()]
                .iter()
                .any(|c| hit(lp, c, &pose, &o.collider, margin))
            {
                return true;
            }
        }
        others
            .into_iter()
            .filter(|x| x.object != h.object)
            .any(|x| {
                let xp = self.held_pose(x, data);
                hit(
                    &pose,
                    &o.collider,
                    &xp,
                    &self.objects[x.object.index()].collider,
                    margin,
                )
            })
    }

    /// The world pose of a held object when its holder is at `data`'s posture.
    pub fn held_pose(&self, held: &Held, data: &KinematicsData) -> Transform {
        data.world_from_link[held.link.index()] * held.link_from_object
    }
}

/// One exact query between two shapes at world poses: (do they intersect, their distance).
/// The distance is 0 when they intersect.
pub fn shape_query(
    a: &Shape,
    pa: &Transform,
    b: &Shape,
    pb: &Transform,
) -> Result<(bool, f64), GeometryError> {
    let (ca, cb) = (a.to_collider()?, b.to_collider()?);
    let inter = query::intersection_test(&world(pa, &ca), &*ca.shape, &world(pb, &cb), &*cb.shape)
        .map(|r| r.intersecting)
        .map_err(|_| GeometryError::BadMesh {
            reason: format!(
                "parry has no intersection test for {} against {}",
                a.kind(),
                b.kind()
            ),
        })?;
    let d = query::distance(&world(pa, &ca), &*ca.shape, &world(pb, &cb), &*cb.shape)
        .map(|r| r.distance)
        .map_err(|_| GeometryError::BadMesh {
            reason: format!(
                "parry has no distance query for {} against {}",
                a.kind(),
                b.kind()
            ),
        })?;
    Ok((inter, if inter { 0.0 } else { d }))
}
