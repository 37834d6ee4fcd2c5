//! MJCF (MuJoCo) figures, read as XML with `roxmltree`.
//!
//! Entry point: [`figure_from_mjcf`].
//!
//! What is read, as MuJoCo's XML reference defines it:
//!
//! - `<compiler angle eulerseq meshdir assetdir>` (angles in degrees unless `angle="radian"`);
//! - `<default>` classes, nested, for `joint` and `geom` attributes, chosen by `class` or the
//!   nearest `childclass`;
//! - `<asset><mesh name file scale>` (STL, OBJ);
//! - the one `<body>` of `<worldbody>` (the figure: its geoms outside bodies are the world's, a
//!   floor plane say, and are left out), its tree of bodies with `pos` and an orientation
//!   (`quat`, `axisangle`, `euler`, `xyaxes`, `zaxis`);
//! - `hinge` joints with `axis`, `pos`, `range` (limited when `limited` is true, or `auto` and a
//!   range is given; otherwise one turn); `ball` joints as three hinges about the body's X, Y and
//!   Z, each within the ball's `range`; a `free` joint (or `<freejoint>`) on the root, which is
//!   the root pose. `slide` joints are refused (manikin's joints between links turn), and so is
//!   `<include>` (not followed) and `<compiler coordinate="global">` (gone from MuJoCo);
//! - geoms `sphere`, `capsule`, `cylinder`, `box`, `ellipsoid`, `mesh`, by `size`, `fromto`,
//!   `pos` and orientation; geoms with `contype` and `conaffinity` both 0 add mass but do not
//!   collide;
//! - masses from `<inertial>`, else from the geoms (`mass`, or `density`, 1000 kg/m3 by
//!   default, times the volume), as `inertiafromgeom` does;
//! - motors (`<actuator><motor joint gear ctrlrange>`): the torque limit `gear` times the largest
//!   control magnitude, when the motor is control-limited.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use super::{
    ellipsoid_points, figure_of, hull_points, mass_of, mesh_vertices, Body, Hinge, ImportError,
    Imported, UNLIMITED,
};
use crate::geometry::{Quat, Shape, Transform, Vec3};

/// Where the efforts of an MJCF figure come from.
const SOURCE: &str = "MJCF motor gear x ctrlrange";

/// MuJoCo's default geom density (kg/m3).
const DEFAULT_DENSITY: f64 = 1000.0;

/// Attributes by element tag, one set per default class.
type Defaults = HashMap<String, HashMap<String, HashMap<String, String>>>;

/// The reading's context.
struct Reader<'a> {
    path: &'a Path,
    degrees: bool,
    eulerseq: String,
    meshdir: PathBuf,
    defaults: Defaults,
    meshes: HashMap<String, (PathBuf, [f64; 3])>,
}

/// The figure of an MJCF document; `path` is the file (for messages and relative meshes).
pub fn figure_from_mjcf(text: &str, path: &Path) -> Result<Imported, ImportError> {
    let invalid = |reason: String| ImportError::Invalid {
        path: path.display().to_string(),
        reason,
    };
    let doc = Document::parse(text).map_err(|e| invalid(format!("not XML: {e}")))?;
    let top = doc.root_element();
    if top.tag_name().name() != "mujoco" {
        return Err(invalid(format!(
            "the top element is <{}>, not <mujoco>",
            top.tag_name().name()
        )));
    }
    if let Some(n) = top.descendants().find(|n| n.has_tag_name("include")) {
        return Err(invalid(format!(
            "line {}: <include> is not followed; merge the included file into this one",
            line_of(&doc, n)
        )));
    }
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut r = Reader {
        path,
        degrees: true,
        eulerseq: "xyz".into(),
        meshdir: base.clone(),
        defaults: Defaults::new(),
        meshes: HashMap::new(),
    };
    for c in top.children().filter(|n| n.has_tag_name("compiler")) {
        if let Some(a) = c.attribute("angle") {
            r.degrees = match a {
                "degree" => true,
                "radian" => false,
                other => {
                    return Err(invalid(format!(
                        "compiler angle `{other}` is not degree or radian"
                    )))
                }
            };
        }
        if let Some(s) = c.attribute("eulerseq") {
            r.eulerseq = s.to_string();
        }
        if c.attribute("coordinate") == Some("global") {
            return Err(invalid(
                "compiler coordinate=\"global\" is not read (MuJoCo itself dropped it); use local \
                 coordinates"
                    .into(),
            ));
        }
        let assetdir = c.attribute("assetdir").map(|d| base.join(d));
        if let Some(d) = c.attribute("meshdir") {
            r.meshdir = base.join(d);
        } else if let Some(d) = assetdir {
            r.meshdir = d;
        }
    }
    for d in top.children().filter(|n| n.has_tag_name("default")) {
        read_defaults(&mut r.defaults, d, None);
    }
    for a in top.children().filter(|n| n.has_tag_name("asset")) {
        for m in a.children().filter(|n| n.has_tag_name("mesh")) {
            let Some(file) = m.attribute("file") else {
                continue;
            };
            let name = m.attribute("name").map(str::to_string).unwrap_or_else(|| {
                Path::new(file)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            let scale = match m.attribute("scale") {
                Some(s) => vec3_of(&r, s, "mesh scale")?.to_array(),
                None => [1.0; 3],
            };
            r.meshes.insert(name, (r.meshdir.join(file), scale));
        }
    }
    let world = top
        .children()
        .find(|n| n.has_tag_name("worldbody"))
        .ok_or_else(|| invalid("it has no <worldbody>".into()))?;
    let roots: Vec<Node> = world
        .children()
        .filter(|n| n.has_tag_name("body"))
        .collect();
    let [root] = roots[..] else {
        let names: Vec<&str> = roots
            .iter()
            .map(|n| n.attribute("name").unwrap_or("?"))
            .collect();
        return Err(invalid(format!(
            "the figure is the one <body> of <worldbody>; this file has {} ({})",
            roots.len(),
            names.join(", ")
        )));
    };
    let efforts = motor_efforts(&r, top)?;
    let mut bodies = Vec::new();
    let mut stack = vec![(root, None::<usize>, None::<String>)];
    let mut unnamed = 0usize;
    while let Some((node, parent, class)) = stack.pop() {
        let class = node.attribute("childclass").map(str::to_string).or(class);
        let body = body_of(
            &r,
            &doc,
            node,
            parent,
            class.as_deref(),
            &efforts,
            &mut unnamed,
        )?;
        bodies.push(body);
        let me = bodies.len() - 1;
        let kids: Vec<Node> = node.children().filter(|n| n.has_tag_name("body")).collect();
        for k in kids.into_iter().rev() {
            stack.push((k, Some(me), class.clone()));
        }
    }
    let model = top.attribute("model").unwrap_or("mjcf");
    figure_of(model, &bodies, Vec::new(), path, SOURCE)
}

/// The 1-based line of a node.
fn line_of(doc: &Document, n: Node) -> u32 {
    doc.text_pos_at(n.range().start).row
}

/// Reads a `<default>` element and its nested classes into `out`.
fn read_defaults(out: &mut Defaults, node: Node, parent: Option<&str>) {
    let class = node
        .attribute("class")
        .unwrap_or(if parent.is_none() { "main" } else { "" })
        .to_string();
    let mut sets = parent.and_then(|p| out.get(p).cloned()).unwrap_or_default();
    for c in node
        .children()
        .filter(|n| n.is_element() && !n.has_tag_name("default"))
    {
        let set = sets.entry(c.tag_name().name().to_string()).or_default();
        for a in c.attributes() {
            set.insert(a.name().to_string(), a.value().to_string());
        }
    }
    out.insert(class.clone(), sets);
    for d in node.children().filter(|n| n.has_tag_name("default")) {
        read_defaults(out, d, Some(&class));
    }
}

/// An element's attribute, or its default class's.
fn attr<'n>(r: &'n Reader, node: Node<'n, 'n>, class: Option<&str>, name: &str) -> Option<String> {
    if let Some(v) = node.attribute(name) {
        return Some(v.to_string());
    }
    let class = node.attribute("class").or(class).unwrap_or("main");
    let tag = node.tag_name().name();
    r.defaults
        .get(class)
        .or_else(|| r.defaults.get("main"))
        .and_then(|s| s.get(tag))
        .and_then(|s| s.get(name))
        .cloned()
}

/// The numbers of an attribute.
fn numbers(r: &Reader, s: &str, what: &str) -> Result<Vec<f64>, ImportError> {
    s.split_whitespace()
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| ImportError::Invalid {
                    path: r.path.display().to_string(),
                    reason: format!("{what} `{s}`: `{t}` is not a finite number"),
                })
        })
        .collect()
}

/// The first number of an attribute (a gear's is the joint's; the others are one number).
fn first_number(r: &Reader, s: &str, what: &str) -> Result<f64, ImportError> {
    numbers(r, s, what)?
        .first()
        .copied()
        .ok_or_else(|| ImportError::Invalid {
            path: r.path.display().to_string(),
            reason: format!("{what} is empty"),
        })
}

fn vec3_of(r: &Reader, s: &str, what: &str) -> Result<Vec3, ImportError> {
    match numbers(r, s, what)?[..] {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(ImportError::Invalid {
            path: r.path.display().to_string(),
            reason: format!("{what} `{s}` is not three numbers"),
        }),
    }
}

/// An angle of the file in radians.
fn angle(r: &Reader, a: f64) -> f64 {
    if r.degrees {
        a.to_radians()
    } else {
        a
    }
}

/// The orientation an element's attributes give (identity when none).
fn orientation(r: &Reader, node: Node, class: Option<&str>) -> Result<Quat, ImportError> {
    let invalid = |reason: String| ImportError::Invalid {
        path: r.path.display().to_string(),
        reason,
    };
    let what = node.attribute("name").unwrap_or(node.tag_name().name());
    if let Some(s) = attr(r, node, class, "quat") {
        let q = numbers(r, &s, "quat")?;
        let [w, x, y, z] = q[..] else {
            return Err(invalid(format!("`{what}`: quat `{s}` is not four numbers")));
        };
        let q = Quat::from_xyzw(x, y, z, w);
        if q.length() < 1e-12 {
            return Err(invalid(format!("`{what}`: quat `{s}` is zero")));
        }
        return Ok(q.normalize());
    }
    if let Some(s) = attr(r, node, class, "axisangle") {
        let [x, y, z, a] = numbers(r, &s, "axisangle")?[..] else {
            return Err(invalid(format!(
                "`{what}`: axisangle `{s}` is not four numbers"
            )));
        };
        let axis = Vec3::new(x, y, z);
        if axis.length() < 1e-12 {
            return Err(invalid(format!(
                "`{what}`: axisangle `{s}` has a zero axis"
            )));
        }
        return Ok(Quat::from_axis_angle(axis.normalize(), angle(r, a)));
    }
    if let Some(s) = attr(r, node, class, "euler") {
        let [a, b, c] = numbers(r, &s, "euler")?[..] else {
            return Err(invalid(format!(
                "`{what}`: euler `{s}` is not three numbers"
            )));
        };
        let seq: Vec<char> = r.eulerseq.chars().collect();
        if seq.len() != 3 {
            return Err(invalid(format!(
                "compiler eulerseq `{}` is not three axes",
                r.eulerseq
            )));
        }
        let mut q = Quat::IDENTITY;
        for (ch, v) in seq.iter().zip([a, b, c]) {
            let axis = match ch.to_ascii_lowercase() {
                'x' => Vec3::X,
                'y' => Vec3::Y,
                'z' => Vec3::Z,
                _ => return Err(invalid(format!("compiler eulerseq `{}`", r.eulerseq))),
            };
            let step = Quat::from_axis_angle(axis, angle(r, v));
            // Lower case: about the moving axes (intrinsic); upper case: the fixed ones.
            q = if ch.is_ascii_lowercase() {
                q * step
            } else {
                step * q
            };
        }
        return Ok(q);
    }
    if let Some(s) = attr(r, node, class, "xyaxes") {
        let [a, b, c, d, e, f] = numbers(r, &s, "xyaxes")?[..] else {
            return Err(invalid(format!(
                "`{what}`: xyaxes `{s}` is not six numbers"
            )));
        };
        let x = Vec3::new(a, b, c).normalize_or_zero();
        let y0 = Vec3::new(d, e, f);
        let y = (y0 - x * x.dot(y0)).normalize_or_zero();
        if x.length() < 0.5 || y.length() < 0.5 {
            return Err(invalid(format!("`{what}`: xyaxes `{s}` are degenerate")));
        }
        let z = x.cross(y);
        return Ok(Quat::from_mat3(&parry3d_f64::math::Matrix::from_cols(
            x, y, z,
        )));
    }
    if let Some(s) = attr(r, node, class, "zaxis") {
        let z = vec3_of(r, &s, "zaxis")?;
        if z.length() < 1e-12 {
            return Err(invalid(format!("`{what}`: zaxis `{s}` is zero")));
        }
        return Ok(Quat::from_rotation_arc(Vec3::Z, z.normalize()));
    }
    Ok(Quat::IDENTITY)
}

/// The pose of an element (`pos` and its orientation).
fn pose(r: &Reader, node: Node, class: Option<&str>) -> Result<Transform, ImportError> {
    let pos = match attr(r, node, class, "pos") {
        Some(s) => vec3_of(r, &s, "pos")?,
        None => Vec3::ZERO,
    };
    Ok(Transform::from_parts(pos, orientation(r, node, class)?))
}

/// Torque limits of the motors, by joint name.
fn motor_efforts(r: &Reader, top: Node) -> Result<HashMap<String, f64>, ImportError> {
    let mut out = HashMap::new();
    for a in top.children().filter(|n| n.has_tag_name("actuator")) {
        for m in a.children().filter(|n| n.has_tag_name("motor")) {
            let Some(joint) = m.attribute("joint") else {
                continue;
            };
            let gear = match attr(r, m, None, "gear") {
                Some(s) => first_number(r, &s, "gear")?,
                None => 1.0,
            };
            let limited = attr(r, m, None, "ctrllimited");
            let range = attr(r, m, None, "ctrlrange");
            let on = match limited.as_deref() {
                Some("true") => true,
                Some("false") => false,
                _ => range.is_some(),
            };
            if let (true, Some(range)) = (on, range) {
                let v = numbers(r, &range, "ctrlrange")?;
                let most = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                if most > 0.0 {
                    out.insert(joint.to_string(), (gear * most).abs());
                }
            }
        }
    }
    Ok(out)
}

/// One `<body>`.
fn body_of(
    r: &Reader,
    doc: &Document,
    node: Node,
    parent: Option<usize>,
    class: Option<&str>,
    efforts: &HashMap<String, f64>,
    unnamed: &mut usize,
) -> Result<Body, ImportError> {
    let invalid = |reason: String| ImportError::Invalid {
        path: r.path.display().to_string(),
        reason,
    };
    let name = match node.attribute("name") {
        Some(n) => n.to_string(),
        None => {
            *unnamed += 1;
            format!("body{unnamed}")
        }
    };
    let parent_from_body = pose(r, node, class)?;
    let mut hinges = Vec::new();
    for j in node
        .children()
        .filter(|n| n.has_tag_name("joint") || n.has_tag_name("freejoint"))
    {
        let line = line_of(doc, j);
        let kind = if j.has_tag_name("freejoint") {
            "free".to_string()
        } else {
            attr(r, j, class, "type").unwrap_or_else(|| "hinge".into())
        };
        let jname = j.attribute("name").map(str::to_string);
        let anchor = match attr(r, j, class, "pos") {
            Some(s) => vec3_of(r, &s, "joint pos")?,
            None => Vec3::ZERO,
        };
        let range = match attr(r, j, class, "range") {
            Some(s) => match numbers(r, &s, "joint range")?[..] {
                [a, b] => Some((angle(r, a), angle(r, b))),
                _ => {
                    return Err(invalid(format!(
                        "line {line}: joint range `{s}` is not two numbers"
                    )))
                }
            },
            None => None,
        };
        let limited = match attr(r, j, class, "limited").as_deref() {
            Some("true") => true,
            Some("false") => false,
            _ => range.is_some(),
        };
        let named = |suffix: &str| match &jname {
            Some(n) if suffix.is_empty() => n.clone(),
            Some(n) => format!("{n}_{suffix}"),
            None => format!(
                "{name}_{}",
                if suffix.is_empty() { "hinge" } else { suffix }
            ),
        };
        match kind.as_str() {
            "free" => {
                if parent.is_some() {
                    return Err(invalid(format!(
                        "line {line}: body `{name}` has a free joint; only the figure's root may \
                         move freely"
                    )));
                }
            }
            "hinge" => {
                let axis = match attr(r, j, class, "axis") {
                    Some(s) => vec3_of(r, &s, "joint axis")?,
                    None => Vec3::Z,
                };
                if axis.length() < 1e-12 {
                    return Err(invalid(format!(
                        "line {line}: joint `{}` has a zero axis",
                        named("")
                    )));
                }
                let (lower, upper) = if limited {
                    range.unwrap_or(UNLIMITED)
                } else {
                    UNLIMITED
                };
                if lower > upper {
                    return Err(invalid(format!(
                        "line {line}: joint `{}` has range [{lower}, {upper}] rad, lower above upper",
                        named("")
                    )));
                }
                let n = named("");
                hinges.push(Hinge {
                    effort: efforts.get(&n).copied(),
                    name: n,
                    axis: axis.normalize(),
                    anchor,
                    lower,
                    upper,
                });
            }
            "ball" => {
                // A ball's range is its largest angle of turn (only the upper value counts).
                let most = if limited {
                    range.map(|(_, b)| b.abs()).unwrap_or(std::f64::consts::PI)
                } else {
                    std::f64::consts::PI
                };
                for (suffix, axis) in [("x", Vec3::X), ("y", Vec3::Y), ("z", Vec3::Z)] {
                    hinges.push(Hinge {
                        name: named(suffix),
                        axis,
                        anchor,
                        lower: -most,
                        upper: most,
                        effort: None,
                    });
                }
            }
            other => {
                return Err(invalid(format!(
                    "line {line}: joint `{}` is of type `{other}`; manikin's joints between links \
                     turn (hinge, ball), and only the root moves freely",
                    named("")
                )))
            }
        }
    }
    // Geometry and mass.
    let mut shapes = Vec::new();
    let mut geom_mass = 0.0;
    let mut geom_moment = Vec3::ZERO;
    for g in node.children().filter(|n| n.has_tag_name("geom")) {
        let Some(geom) = geom_of(r, doc, g, class)? else {
            continue;
        };
        let density = match attr(r, g, class, "density") {
            Some(s) => first_number(r, &s, "geom density")?,
            None => DEFAULT_DENSITY,
        };
        let own = match geom.volume {
            Some((v, c)) => Some((v * density, c)),
            None => mass_of(geom.mass_shape.as_ref().unwrap_or(&geom.shape), density),
        };
        if let Some((m, c)) = own {
            let m = match attr(r, g, class, "mass") {
                Some(s) => first_number(r, &s, "geom mass")?,
                None => m,
            }
            .max(0.0);
            geom_mass += m;
            geom_moment += c * m;
        }
        if geom.collides {
            shapes.push(geom.shape);
        }
    }
    let (mass_kg, com_m) = match node.children().find(|n| n.has_tag_name("inertial")) {
        Some(i) => {
            let m = match i.attribute("mass") {
                Some(s) => first_number(r, s, "inertial mass")?,
                None => 0.0,
            };
            let c = match i.attribute("pos") {
                Some(s) => vec3_of(r, s, "inertial pos")?,
                None => Vec3::ZERO,
            };
            (m.max(0.0), c)
        }
        None if geom_mass > 0.0 => (geom_mass, geom_moment / geom_mass),
        None => (0.0, Vec3::ZERO),
    };
    Ok(Body {
        name,
        parent,
        parent_from_body,
        hinges,
        shapes,
        mass_kg,
        com_m,
    })
}

/// A geom as manikin reads it.
struct Geom {
    /// Its collision shape in its body's frame (a hull containing it, for the kinds without an
    /// exact shape).
    shape: Shape,
    /// Whether it collides (`contype` or `conaffinity` non-zero).
    collides: bool,
    /// A cylinder's and an ellipsoid's own volume (m3) and centre, for its mass (not the larger
    /// hull that stands for it in collision).
    volume: Option<(f64, Vec3)>,
    /// A mesh's exact convex hull, for its mass (MuJoCo's `inertia="convex"`), not the
    /// simplified hull that contains it.
    mass_shape: Option<Shape>,
}

/// A geom of a body; `None` for one manikin leaves out (a plane or a height field).
fn geom_of(
    r: &Reader,
    doc: &Document,
    g: Node,
    class: Option<&str>,
) -> Result<Option<Geom>, ImportError> {
    let line = line_of(doc, g);
    let invalid = |reason: String| ImportError::Invalid {
        path: r.path.display().to_string(),
        reason: format!("line {line}: {reason}"),
    };
    let kind = attr(r, g, class, "type").unwrap_or_else(|| "sphere".into());
    let size = match attr(r, g, class, "size") {
        Some(s) => numbers(r, &s, "geom size")?,
        None => Vec::new(),
    };
    let need = |k: usize| -> Result<(), ImportError> {
        if size.len() < k || size[..k].iter().any(|x| *x <= 0.0) {
            Err(invalid(format!(
                "a {kind} geom needs {k} positive size values, got `{}`",
                attr(r, g, class, "size").unwrap_or_default()
            )))
        } else {
            Ok(())
        }
    };
    let fromto = match attr(r, g, class, "fromto") {
        Some(s) => match numbers(r, &s, "fromto")?[..] {
            [a, b, c, d, e, f] => Some((Vec3::new(a, b, c), Vec3::new(d, e, f))),
            _ => return Err(invalid(format!("fromto `{s}` is not six numbers"))),
        },
        None => None,
    };
    let at = pose(r, g, class)?;
    // A pose along a fromto segment: centred on it, Z along it.
    let along = |a: Vec3, b: Vec3| {
        let d = b - a;
        Transform::from_parts(
            (a + b) * 0.5,
            Quat::from_rotation_arc(Vec3::Z, d.normalize_or(Vec3::Z)),
        )
    };
    let pi = std::f64::consts::PI;
    let mut volume = None;
    let mut mass_shape = None;
    let shape = match kind.as_str() {
        "sphere" => {
            need(1)?;
            Shape::Sphere {
                center: at.translation.to_array(),
                radius: size[0],
            }
        }
        "capsule" => {
            need(1)?;
            let (a, b) = match fromto {
                Some(ab) => ab,
                None => {
                    need(2)?;
                    (
                        at.transform_point(Vec3::new(0.0, 0.0, -size[1])),
                        at.transform_point(Vec3::new(0.0, 0.0, size[1])),
                    )
                }
            };
            Shape::Capsule {
                a: a.to_array(),
                b: b.to_array(),
                radius: size[0],
            }
        }
        "cylinder" => {
            need(1)?;
            let (pose, half) = match fromto {
                Some((a, b)) => (along(a, b), (b - a).length() / 2.0),
                None => {
                    need(2)?;
                    (at, size[1])
                }
            };
            if half <= 0.0 {
                return Err(invalid("a cylinder of zero length".into()));
            }
            volume = Some((pi * size[0] * size[0] * 2.0 * half, pose.translation));
            Shape::Cylinder {
                radius: size[0],
                half_height: half,
            }
            .transformed(&pose)
        }
        "box" => {
            let (pose, half) = match fromto {
                Some((a, b)) => {
                    need(2)?;
                    (along(a, b), [size[0], size[1], (b - a).length() / 2.0])
                }
                None => {
                    need(3)?;
                    (at, [size[0], size[1], size[2]])
                }
            };
            Shape::Box {
                center: [0.0; 3],
                half_extents: half,
                rotation: [0.0, 0.0, 0.0, 1.0],
            }
            .transformed(&pose)
        }
        "ellipsoid" => {
            need(3)?;
            volume = Some((4.0 / 3.0 * pi * size[0] * size[1] * size[2], at.translation));
            Shape::Convex {
                points: ellipsoid_points([size[0], size[1], size[2]], &at),
            }
        }
        "mesh" => {
            let Some(mesh) = attr(r, g, class, "mesh") else {
                return Err(invalid("a mesh geom without `mesh`".into()));
            };
            let Some((file, scale)) = r.meshes.get(&mesh) else {
                return Err(invalid(format!("mesh `{mesh}` is not in <asset>")));
            };
            let verts: Vec<Vec3> = mesh_vertices(file, *scale, r.path)?
                .into_iter()
                .map(|v| at.transform_point(v))
                .collect();
            mass_shape = Some(Shape::Convex {
                points: verts.iter().map(|v| v.to_array()).collect(),
            });
            Shape::Convex {
                points: hull_points(&verts),
            }
        }
        "plane" | "hfield" | "sdf" => return Ok(None),
        other => return Err(invalid(format!("geom type `{other}` is not read"))),
    };
    let flag = |name: &str| -> Result<i64, ImportError> {
        match attr(r, g, class, name) {
            Some(s) => s
                .trim()
                .parse::<i64>()
                .map_err(|_| invalid(format!("{name} `{s}` is not an integer"))),
            None => Ok(1),
        }
    };
    let collides = flag("contype")? != 0 || flag("conaffinity")? != 0;
    Ok(Some(Geom {
        shape,
        collides,
        volume,
        mass_shape,
    }))
}
