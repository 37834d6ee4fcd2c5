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
mod bound;
pub mod clear;
mod contacts;
mod pair;
mod upright;

pub use allowed::AllowedPairs;
pub use pair::shape_query;

use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::shape::{HalfSpace, SharedShape};
use serde::Serialize;

use bound::{apart, culling_box, Bound};
use pair::{aabb_of, bounding_sphere, dist, hit, missing_query, shape_kind, world};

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
    /// Keep the object upright: the axis of the object (its frame) that points up where it is
    /// picked up, and how far it may tip from vertical (rad). `None`: it may turn freely.
    pub upright: Option<(Vec3, f64)>,
}

impl Held {
    /// How far the held object's up axis tips from vertical at world pose `pose` (rad); 0 for a
    /// hold without an up axis.
    pub fn tilt(&self, pose: &Transform) -> f64 {
        self.upright.map_or(0.0, |(axis, _)| {
            (pose.rotation * axis).dot(Vec3::Z).clamp(-1.0, 1.0).acos()
        })
    }

    /// Whether the held object at world pose `pose` is within its upright tolerance.
    pub fn upright_at(&self, pose: &Transform) -> bool {
        self.upright.is_none_or(|(_, tol)| self.tilt(pose) <= tol)
    }
}

/// The distance between two boxes (0 where they overlap): a lower bound of the distance
/// between anything inside them.
fn box_gap(a: &Aabb, b: &Aabb) -> f64 {
    let gap = |lo_a: f64, hi_a: f64, lo_b: f64, hi_b: f64| (lo_a - hi_b).max(lo_b - hi_a).max(0.0);
    let x = gap(a.mins.x, a.maxs.x, b.mins.x, b.maxs.x);
    let y = gap(a.mins.y, a.maxs.y, b.mins.y, b.maxs.y);
    let z = gap(a.mins.z, a.maxs.z, b.mins.z, b.maxs.z);
    (x * x + y * y + z * z).sqrt()
}

/// The figure's and the scene's colliders, ready for queries. Immutable and `Sync`.
#[derive(Clone)]
pub struct CollisionWorld {
    objects: Vec<WorldObject>,
    /// Per object, its world bounding box: the bound that culls the clearance queries.
    boxes: Vec<Aabb>,
    bvh: Bvh,
    /// The floor: its height, which links may touch it, and its half-space at that height.
    floor: Option<(f64, Vec<bool>, Collider)>,
    links: Vec<Vec<Collider>>,
    /// Per link, the cheap bounds of each of its colliders (the pre-checks of [`bound`]).
    link_bounds: Vec<Vec<Bound>>,
    /// Per object, the cheap bounds of its collider, in the object's frame.
    object_bounds: Vec<Bound>,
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

/// The colliders of each link of `figure`.
pub fn link_colliders(figure: &Figure) -> Result<Vec<Vec<Collider>>, GeometryError> {
    figure
        .links()
        .iter()
        .map(|l| l.shapes.iter().map(Shape::to_collider).collect())
        .collect()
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
        let link_bounds = links
            .iter()
            .map(|cs| cs.iter().map(Bound::of).collect())
            .collect();
        let object_bounds = objects.iter().map(|o| Bound::of(&o.collider)).collect();
        let world = CollisionWorld {
            objects,
            boxes,
            bvh,
            floor,
            links,
            link_bounds,
            object_bounds,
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
                // A held object is never tested against itself.
                for (nb, b) in right.iter().filter(|(_, b)| !std::ptr::eq(*a, *b)) {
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
    #[allow(clippy::too_many_arguments)]
    fn shapes_hit_scene(
        &self,
        colliders: &[Collider],
        bounds: &[Bound],
        pose: &Transform,
        link: Option<LinkId>,
        skip_object: Option<usize>,
        margin: f64,
        room: f64,
    ) -> Option<Body> {
        let aabb = culling_box(pose, bounds)?.loosened((margin + room).max(0.0));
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
            let ob = &self.object_bounds[i];
            if colliders.iter().zip(bounds).any(|(c, b)| {
                !apart(pose, b, &o.world_from_object, ob, margin + room)
                    && hit(pose, c, &o.world_from_object, &o.collider, margin + room)
            }) {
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
        self.link_hits_scene_apart(link, world_from_link, margin, 0.0)
    }

    /// [`CollisionWorld::link_hits_scene`] with `room` more than `margin` kept from the
    /// objects (not from the floor, which the figure stands on).
    pub fn link_hits_scene_apart(
        &self,
        link: LinkId,
        world_from_link: &Transform,
        margin: f64,
        room: f64,
    ) -> Option<Body> {
        self.shapes_hit_scene(
            &self.links[link.index()],
            &self.link_bounds[link.index()],
            world_from_link,
            Some(link),
            None,
            margin,
            room,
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
        self.links_hit_from(a, pa, self.link_centre(a, pa), b, pb, margin)
    }

    /// The world centre of `link`'s bounding sphere at `pose` (for [`Self::links_hit_from`]).
    pub fn link_centre(&self, link: LinkId, pose: &Transform) -> Vec3 {
        pose.transform_point(self.link_spheres[link.index()].0)
    }

    /// [`Self::links_hit`] with `a`'s bounding-sphere centre given (computed once for the many
    /// links one link is tested against).
    pub fn links_hit_from(
        &self,
        a: LinkId,
        pa: &Transform,
        centre_a: Vec3,
        b: LinkId,
        pb: &Transform,
        margin: f64,
    ) -> bool {
        let (ca, cb) = (&self.links[a.index()], &self.links[b.index()]);
        let (ra, (sb, rb)) = (self.link_spheres[a.index()].1, self.link_spheres[b.index()]);
        let reach = ra + rb + margin.max(0.0);
        if (centre_a - pb.transform_point(sb)).length_squared() > reach * reach {
            return false;
        }
        let (bnd_a, bnd_b) = (&self.link_bounds[a.index()], &self.link_bounds[b.index()]);
        let (Some(ba), Some(bb)) = (culling_box(pa, bnd_a), culling_box(pb, bnd_b)) else {
            return false;
        };
        if !ba.loosened(margin.max(0.0)).intersects(&bb) {
            return false;
        }
        ca.iter().zip(bnd_a).any(|(x, xb)| {
            cb.iter()
                .zip(bnd_b)
                .any(|(y, yb)| !apart(pa, xb, pb, yb, margin) && hit(pa, x, pb, y, margin))
        })
    }

    /// The exact distances from `link` at `world_from_link` to the nearest scene object and to
    /// the floor it may not touch (`inf` where there is none).
    pub fn link_clearances(&self, link: LinkId, world_from_link: &Transform) -> (f64, f64) {
        let (objects, _) = self.nearest_object(link, world_from_link);
        let mut floor = f64::INFINITY;
        let cs = &self.links[link.index()];
        if let Some((h, allowed, _)) = &self.floor {
            if !allowed[link.index()] {
                if let Some(bb) = aabb_of(world_from_link, cs) {
                    floor = (bb.mins.z - h).max(0.0);
                }
            }
        }
        (objects, floor)
    }

    /// The exact distance from `link` to the nearest scene object it may not touch, and which
    /// (the first in the scene's order among equally near ones); `(inf, None)` without any.
    /// Culled by bounding boxes: an object whose box is farther from the link's box than the
    /// nearest exact distance found (from the object whose box is nearest) cannot be nearer,
    /// and is not queried; the result is the same as querying every object.
    fn nearest_object(&self, link: LinkId, world_from_link: &Transform) -> (f64, Option<usize>) {
        let cs = &self.links[link.index()];
        let exact = |o: &WorldObject| {
            cs.iter()
                .map(|c| dist(world_from_link, c, &o.world_from_object, &o.collider))
                .fold(f64::INFINITY, f64::min)
        };
        let candidates = |i: &usize| !self.is_held(*i) && !self.objects[*i].allowed[link.index()];
        let Some(lb) = culling_box(world_from_link, &self.link_bounds[link.index()]) else {
            return (f64::INFINITY, None);
        };
        let gaps: Vec<(usize, f64)> = (0..self.objects.len())
            .filter(candidates)
            .map(|i| (i, box_gap(&lb, &self.boxes[i])))
            .collect();
        let Some(&(first, _)) = gaps.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
            return (f64::INFINITY, None);
        };
        let bound = exact(&self.objects[first]);
        let mut best = (f64::INFINITY, None);
        // (a box's gap may round a hair above the exact distance it bounds: a nanometre's slack)
        let cut = bound + 1e-9 * (1.0 + bound);
        for (i, gap) in gaps {
            if gap > cut && i != first {
                continue;
            }
            let d = if i == first {
                bound
            } else {
                exact(&self.objects[i])
            };
            if d < best.0 {
                best = (d, Some(i));
            }
        }
        best
    }

    /// The exact distance from `link` at `world_from_link` to the nearest scene body it may not
    /// touch, and that body; `(inf, None)` in an empty scene.
    pub fn link_clearance(&self, link: LinkId, world_from_link: &Transform) -> (f64, Option<Body>) {
        let cs = &self.links[link.index()];
        let (d, i) = self.nearest_object(link, world_from_link);
        let mut best = (d, i.map(|i| Body::Object(ObjectId::from_index(i))));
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

    /// Whether held object `h` at world pose `pose` comes closer than `margin` to the scene.
    pub fn held_hits_scene_at(&self, h: &Held, pose: &Transform, margin: f64) -> bool {
        let o = &self.objects[h.object.index()];
        self.shapes_hit_scene(
            std::slice::from_ref(&o.collider),
            std::slice::from_ref(&self.object_bounds[h.object.index()]),
            pose,
            None,
            Some(h.object.index()),
            margin,
            0.0,
        )
        .is_some()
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
        let ob = &self.object_bounds[h.object.index()];
        if with_scene
            && self
                .shapes_hit_scene(
                    cs,
                    std::slice::from_ref(ob),
                    &pose,
                    None,
                    Some(h.object.index()),
                    margin,
                    0.0,
                )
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
                .zip(&self.link_bounds[l.index()])
                .any(|(c, cb)| {
                    !apart(lp, cb, &pose, ob, margin) && hit(lp, c, &pose, &o.collider, margin)
                })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{build_human, BodyParameters, Sex};
    use crate::scene::{Floor, SceneObject};

    fn world_with_floor() -> CollisionWorld {
        let figure = build_human(&BodyParameters {
            stature_m: 1.75,
            mass_kg: 75.0,
            sex: Sex::Male,
        })
        .expect("the default human builds");
        let scene = Scene {
            objects: vec![SceneObject::test_box(
                "crate",
                [0.1, 0.1, 0.1],
                [0.5, 0.0, 1.0],
                true,
                1.0,
            )],
            floor: Some(Floor {
                height_m: 0.0,
                allowed_links: Vec::new(),
            }),
        };
        CollisionWorld::new(&figure, &scene).expect("boxes and capsules have every query")
    }

    /// The clearance queries culled by bounding boxes give what querying every object gives:
    /// the same distance and the same nearest object (the first of equally near ones), for
    /// every link at random poses among 60 random boxes and spheres.
    #[test]
    fn culled_clearances_are_the_brute_force_ones() {
        use rand::{Rng, SeedableRng};
        let figure = build_human(&BodyParameters {
            stature_m: 1.75,
            mass_kg: 75.0,
            sex: Sex::Male,
        })
        .expect("the default human builds");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut objects = Vec::new();
        for k in 0..60 {
            let at = [
                rng.random_range(-1.5..1.5),
                rng.random_range(-1.5..1.5),
                rng.random_range(0.0..2.0),
            ];
            let size = [
                rng.random_range(0.02..0.4),
                rng.random_range(0.02..0.4),
                rng.random_range(0.02..0.4),
            ];
            objects.push(SceneObject::test_box(
                &format!("b{k}"),
                size,
                at,
                false,
                0.0,
            ));
        }
        // Two boxes at the same place: a tie, which the first must win.
        objects.push(SceneObject::test_box(
            "twin_a",
            [0.1; 3],
            [0.4, 0.0, 1.0],
            false,
            0.0,
        ));
        objects.push(SceneObject::test_box(
            "twin_b",
            [0.1; 3],
            [0.4, 0.0, 1.0],
            false,
            0.0,
        ));
        let scene = Scene {
            objects,
            floor: None,
        };
        let w = CollisionWorld::new(&figure, &scene).expect("boxes");
        for trial in 0..400 {
            let l = LinkId::from_index(trial % w.links.len());
            let p = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(0.2..1.8),
            );
            let axis = Vec3::new(rng.random(), rng.random(), rng.random::<f64>() + 0.1).normalize();
            let pose = Transform::from_parts(
                if trial == 0 {
                    Vec3::new(0.4, 0.0, 1.3)
                } else {
                    p
                },
                crate::geometry::Quat::from_axis_angle(axis, rng.random_range(0.0..6.0)),
            );
            let mut brute = (f64::INFINITY, None);
            for (i, o) in w.objects.iter().enumerate() {
                for c in &w.links[l.index()] {
                    let d = dist(&pose, c, &o.world_from_object, &o.collider);
                    if d < brute.0 {
                        brute = (d, Some(i));
                    }
                }
            }
            assert_eq!(w.nearest_object(l, &pose), brute, "trial {trial}");
            assert_eq!(w.link_clearances(l, &pose).0, brute.0);
        }
        // At the twins (overlapping both, d = 0): the first in the scene's order, as by brute force.
        let at_twins = Transform::from_translation(Vec3::new(0.4, 0.0, 1.0));
        let (d, i) = w.nearest_object(LinkId::from_index(0), &at_twins);
        assert_eq!(d, 0.0);
        let twin_b = w.objects.iter().position(|o| o.name == "twin_b");
        assert_ne!(i, twin_b);
    }

    /// The culled queries (one sphere per link, owner-frame boxes, the BVH, the plane
    /// pre-checks) decide every pair as the exact query of every collider pair does: self
    /// collisions and scene hits of the human in random postures (the torso's hulls against the
    /// arms' capsules among them) beside random boxes, at margins 0, 1 cm and 5 cm.
    #[test]
    fn culled_hits_are_the_exact_ones() {
        use rand::{Rng, SeedableRng};
        let figure = build_human(&BodyParameters {
            stature_m: 1.75,
            mass_kg: 75.0,
            sex: Sex::Male,
        })
        .expect("the default human builds");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let objects = (0..25)
            .map(|k| {
                let at = [
                    rng.random_range(-0.8..0.8),
                    rng.random_range(-0.8..0.8),
                    rng.random_range(0.0..1.9),
                ];
                let size = [
                    rng.random_range(0.02..0.3),
                    rng.random_range(0.02..0.3),
                    rng.random_range(0.02..0.3),
                ];
                SceneObject::test_box(&format!("b{k}"), size, at, false, 0.0)
            })
            .collect();
        let scene = Scene {
            objects,
            floor: None,
        };
        let w = CollisionWorld::new(&figure, &scene).expect("boxes");
        let mut data = KinematicsData::new(&figure);
        let root = figure.standing_root(0.0, 0.0, 0.0).transform();
        let n = figure.links().len();
        let (mut self_hits, mut scene_hits, mut pairs) = (0, 0, 0);
        for trial in 0..300 {
            let q: Vec<f64> = figure
                .dofs()
                .iter()
                .map(|d| rng.random_range(d.lower_rad..=d.upper_rad))
                .collect();
            crate::kinematics::forward_kinematics(&figure, &root, &q, &mut data);
            let margin = [0.0, 0.01, 0.05][trial % 3];
            for i in 0..n {
                let (a, pa) = (LinkId::from_index(i), data.world_from_link[i]);
                for j in i + 1..n {
                    let (b, pb) = (LinkId::from_index(j), data.world_from_link[j]);
                    let exact = w.links[i]
                        .iter()
                        .any(|x| w.links[j].iter().any(|y| hit(&pa, x, &pb, y, margin)));
                    assert_eq!(w.links_hit(a, &pa, b, &pb, margin), exact, "{i} {j}");
                    pairs += 1;
                    self_hits += exact as usize;
                }
                let exact = w.objects.iter().any(|o| {
                    w.links[i]
                        .iter()
                        .any(|c| hit(&pa, c, &o.world_from_object, &o.collider, margin))
                });
                assert_eq!(w.link_hits_scene(a, &pa, margin).is_some(), exact, "{i}");
                scene_hits += exact as usize;
            }
        }
        // Both outcomes occur often: the comparison is not of misses only.
        assert!(
            self_hits > 100 && self_hits < pairs / 2,
            "{self_hits} of {pairs}"
        );
        assert!(scene_hits > 100, "{scene_hits}");
    }

    #[test]
    fn a_half_space_against_a_half_space_has_no_query() {
        let half = Collider {
            owner_from_shape: Transform::IDENTITY,
            shape: SharedShape::new(HalfSpace::new(Vec3::Z)),
        };
        assert!(missing_query(&half, &half).is_some());
    }

    /// A held object whose shape parry cannot test against the floor is refused when the world
    /// is built, naming both bodies, rather than answering "no contact" in every query.
    #[test]
    fn a_pair_without_a_query_is_refused_with_both_names() {
        let mut w = world_with_floor();
        w.objects[0].collider = Collider {
            owner_from_shape: Transform::IDENTITY,
            shape: SharedShape::new(HalfSpace::new(Vec3::X)),
        };
        // Not held, the object never meets the floor: the world stands.
        assert!(w.check_pairs().is_ok());
        let holder = LinkId::from_index(w.links.len() - 1);
        let held = w.with_held(vec![Held {
            object: ObjectId::from_index(0),
            link: holder,
            link_from_object: Transform::IDENTITY,
            upright: None,
        }]);
        match held {
            Ok(_) => panic!("a half-space held against the floor must be refused"),
            Err(GeometryError::UnsupportedPair(p)) => {
                let names = [p.a.as_str(), p.b.as_str()];
                assert!(names.contains(&"floor") && names.contains(&"crate"), "{p}");
                assert_eq!(p.a_kind, "halfspace");
            }
            Err(other) => panic!("expected an unsupported pair, got {other}"),
        }
    }
}
