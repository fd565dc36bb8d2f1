//! The humanoid asset: a binary glTF file whose node tree is the skeleton in its rest pose.
//!
//! Layout (format `physdiff-humanoid`, version 1):
//! - one node per joint, named after it, translated by its offset from the parent joint, no rotation
//!   or scale; its children are its child joints and its shapes. Its `extras.physdiff`:
//!   `{"joint": {"type": "free"|"spherical"|"revolute"|"fixed", "axis": [x,y,z], "lower": rad,
//!   "upper": rad}, "body": {"mass": kg, "com": [x,y,z]}}` (axis and limits for revolute joints only;
//!   infinite limits are written as `null`);
//! - one node per collision shape, a child of its joint node, placed by translation and rotation in
//!   the body frame, carrying a triangle mesh of the shape (so any glTF viewer shows the character)
//!   and `extras.physdiff = {"shape": {"type": "sphere"|"capsule"|"box", "radius": m,
//!   "half_height": m, "half_extents": [x,y,z]}}` (capsules run along the node's Y axis);
//! - the mannequin ([`crate::mannequin`], a skinned mesh bound to the joint nodes, as
//!   [`super::skin`] writes it) at the scene's root, for any glTF viewer; the loader ignores it
//!   (it has no `physdiff` extras) and the viewer builds the same mesh from the humanoid;
//! - the scene's `extras.physdiff`: `{"format": "physdiff-humanoid", "version": 1, "up": "+y",
//!   "forward": "+x", "right": "+z", "units": "m kg rad"}`.
//!
//! Inertia is not stored: [`crate::humanoid::Body::inertia_about_com`] computes it from the shapes.
//! Nodes without `physdiff` extras are ignored on load, so a file edited in Blender still loads.

use std::path::Path;

use glam::{Quat, Vec3};
use gltf::json;
use serde_json::{Value, json as j};

use super::atomic::write_atomic;
use super::skin::push_mannequin;
use crate::error::{Result, SimError};
use crate::formats::glb::{GlbBuilder, extras};
use crate::humanoid::{Body, Geometry, Humanoid, Iso3, Joint, JointKind, Shape};
use crate::mannequin::Mannequin;
use crate::mesh::TriMesh;

/// The `format` string of the scene extras.
pub(crate) const HUMANOID_FORMAT: &str = "physdiff-humanoid";
/// The layout version written and understood.
pub(crate) const HUMANOID_VERSION: u64 = 1;

fn limit_json(v: f32) -> Value {
    if v.is_finite() { j!(v) } else { Value::Null }
}

fn colour_of(name: &str) -> [f32; 4] {
    if name.starts_with("left_") {
        [0.30, 0.45, 0.80, 1.0]
    } else if name.starts_with("right_") {
        [0.80, 0.35, 0.30, 1.0]
    } else {
        [0.75, 0.72, 0.66, 1.0]
    }
}

/// The three materials of a character: centre, left, right.
pub(crate) fn push_materials(b: &mut GlbBuilder) -> [json::Index<json::Material>; 3] {
    [
        b.push_material("centre", colour_of("")),
        b.push_material("left", colour_of("left_")),
        b.push_material("right", colour_of("right_")),
    ]
}

/// Pushes one character: a node per joint (named `prefix` + the joint's name, with the layout's
/// extras) holding its shapes' mesh nodes when `materials` are given (none: the joints alone).
/// Returns the joint nodes, index = joint index; the first is the root of the character's tree.
pub(crate) fn push_character(
    b: &mut GlbBuilder,
    h: &Humanoid,
    materials: Option<&[json::Index<json::Material>; 3]>,
    prefix: &str,
) -> Vec<json::Index<json::Node>> {
    let n = h.joints().len();
    let mut nodes = Vec::with_capacity(n);
    for joint in h.joints() {
        let kind = match joint.kind {
            JointKind::Revolute { axis, lower, upper } => j!({
                "type": "revolute", "axis": axis.to_array(), "lower": limit_json(lower), "upper": limit_json(upper)
            }),
            k => j!({ "type": k.name() }),
        };
        nodes.push(b.root.push(json::Node {
            name: Some(format!("{prefix}{}", joint.name)),
            translation: (joint.offset != Vec3::ZERO).then(|| joint.offset.to_array()),
            extras: extras(&j!({ "physdiff": {
                "joint": kind,
                "body": { "mass": joint.body.mass, "com": joint.body.com.to_array() }
            }})),
            ..Default::default()
        }));
    }
    let mut children: Vec<Vec<json::Index<json::Node>>> = vec![Vec::new(); n];
    for (i, joint) in h.joints().iter().enumerate() {
        if let Some(p) = joint.parent {
            children[p].push(nodes[i]);
        }
    }
    for (i, joint) in h.joints().iter().enumerate() {
        let Some(materials) = materials else { break };
        let material = match joint.name.split('_').next() {
            Some("left") => materials[1],
            Some("right") => materials[2],
            _ => materials[0],
        };
        for (k, shape) in joint.body.shapes.iter().enumerate() {
            let name = format!("{prefix}{}/shape{k}", joint.name);
            let mesh = b.push_mesh(&TriMesh::of(&shape.geometry), Some(material), &name);
            let geometry = match shape.geometry {
                Geometry::Sphere { radius } => j!({ "type": "sphere", "radius": radius }),
                Geometry::Capsule {
                    radius,
                    half_height,
                } => {
                    j!({ "type": "capsule", "radius": radius, "half_height": half_height })
                }
                Geometry::Cuboid { half_extents } => {
                    j!({ "type": "box", "half_extents": half_extents.to_array() })
                }
            };
            let t = shape.body_from_shape;
            let node = b.root.push(json::Node {
                name: Some(name),
                mesh: Some(mesh),
                translation: (t.translation != Vec3::ZERO).then(|| t.translation.to_array()),
                rotation: (t.rotation != Quat::IDENTITY)
                    .then(|| json::scene::UnitQuaternion(t.rotation.to_array())),
                extras: extras(&j!({ "physdiff": { "shape": geometry } })),
                ..Default::default()
            });
            children[i].push(node);
        }
    }
    for (i, c) in children.into_iter().enumerate() {
        if !c.is_empty() {
            b.root.nodes[nodes[i].value()].children = Some(c);
        }
    }
    nodes
}

/// Encodes a humanoid as `.glb` bytes (see the module docs for the layout).
pub fn humanoid_to_glb(h: &Humanoid) -> Result<Vec<u8>> {
    let mut b = GlbBuilder::new("physdiff humanoid exporter");
    let materials = push_materials(&mut b);
    // Joint nodes first, in joint order, so that node i is joint i.
    let nodes = push_character(&mut b, h, Some(&materials), "");
    let mut roots = vec![nodes[0]];
    if let Ok(m) = Mannequin::build(h) {
        roots.push(push_mannequin(&mut b, &m, &nodes, "mannequin"));
    }
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: extras(&j!({ "physdiff": {
            "format": HUMANOID_FORMAT, "version": HUMANOID_VERSION,
            "up": "+y", "forward": "+x", "right": "+z", "units": "m kg rad"
        }})),
        name: Some("humanoid".into()),
        nodes: roots,
    });
    b.root.scene = Some(scene);
    b.finish()
}

/// Writes a humanoid to `path` as `.glb` (atomically).
pub fn save_humanoid(h: &Humanoid, path: &Path) -> Result<()> {
    write_atomic(path, &humanoid_to_glb(h)?)
}

/// A humanoid asset is refused unread above this size (today's is 0.3 MB).
pub(crate) const MAX_ASSET_BYTES: u64 = 64 << 20;

/// Loads a humanoid from a `.glb` or `.gltf` file in the layout of the module docs (at most
/// [`MAX_ASSET_BYTES`]).
pub fn load_humanoid(path: &Path) -> Result<Humanoid> {
    let bytes = super::limited::read_limited(path, MAX_ASSET_BYTES)?;
    humanoid_from_gltf(&bytes).map_err(|m| SimError::format(path, m))
}

fn physdiff_extras(raw: &json::Extras) -> Option<Value> {
    let v: Value = serde_json::from_str(raw.as_ref()?.get()).ok()?;
    v.get("physdiff").cloned()
}

fn f32_of(v: &Value, key: &str) -> std::result::Result<f32, String> {
    match v.get(key) {
        Some(Value::Null) => Ok(f32::NAN),
        Some(x) => x
            .as_f64()
            .map(|x| x as f32)
            .ok_or_else(|| format!("{key} is not a number")),
        None => Err(format!("missing {key}")),
    }
}

fn vec3_of(v: &Value, key: &str) -> std::result::Result<Vec3, String> {
    let a = v
        .get(key)
        .and_then(Value::as_array)
        .ok_or_else(|| format!("missing {key}"))?;
    let xs: Vec<f32> = a
        .iter()
        .filter_map(Value::as_f64)
        .map(|x| x as f32)
        .collect();
    match xs[..] {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("{key} must be three numbers")),
    }
}

/// The most joints an asset may have (the humanoid has 15).
pub(crate) const MAX_JOINTS: usize = 256;

/// An error if a mesh primitive names an accessor that does not exist: gltf-json 1.4.1's
/// validation indexes the POSITION accessor before checking it (a panic, found by the fuzzer).
fn check_primitive_accessors(root: &gltf::json::Root) -> std::result::Result<(), String> {
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for index in prim.attributes.values() {
                if index.value() >= root.accessors.len() {
                    return Err(format!(
                        "not a glTF file: mesh {m} primitive {p}: an attribute names accessor {} of {}",
                        index.value(),
                        root.accessors.len()
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Parses the asset from bytes; the error is one line without the file name. The joint nodes
/// must form a tree of at most [`MAX_JOINTS`] (a node reached twice is refused: a node graph with
/// a cycle made the walk below grow without end, found by the fuzzer).
pub fn humanoid_from_gltf(bytes: &[u8]) -> std::result::Result<Humanoid, String> {
    // Parsed once: the accessors checked, then gltf's validation (what `Gltf::from_slice` runs).
    let not_gltf = |e: gltf::Error| format!("not a glTF file: {e}");
    let unchecked = gltf::Gltf::from_slice_without_validation(bytes).map_err(not_gltf)?;
    check_primitive_accessors(unchecked.document.as_json())?;
    let doc = gltf::Document::from_json(unchecked.document.into_json()).map_err(not_gltf)?;
    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or("no scene")?;
    let meta = physdiff_extras(scene.extras())
        .ok_or("the scene has no physdiff extras: not a humanoid asset")?;
    if meta.get("format").and_then(Value::as_str) != Some(HUMANOID_FORMAT) {
        return Err(format!("scene extras are not format {HUMANOID_FORMAT}"));
    }
    match meta.get("version").and_then(Value::as_u64) {
        Some(HUMANOID_VERSION) => {}
        v => {
            return Err(format!(
                "humanoid layout version {v:?} is not supported (expected {HUMANOID_VERSION})"
            ));
        }
    }
    // Joint nodes, each with its parent node; visited depth-first from the scene roots.
    let mut joints: Vec<(usize, Option<usize>, Joint)> = Vec::new();
    let mut stack: Vec<(gltf::Node, Option<usize>)> = scene.nodes().map(|n| (n, None)).collect();
    stack.reverse();
    let mut visited = vec![false; doc.nodes().len()];
    while let Some((node, parent_joint)) = stack.pop() {
        let name = node.name().unwrap_or("").to_string();
        if std::mem::replace(&mut visited[node.index()], true) {
            return Err(format!(
                "node {} ({name:?}) is reached twice: the nodes must form a tree",
                node.index()
            ));
        }
        if joints.len() > MAX_JOINTS {
            return Err(format!("more than {MAX_JOINTS} joints"));
        }
        let Some(x) = physdiff_extras(node.extras()) else {
            continue;
        };
        let Some(jx) = x.get("joint") else { continue };
        let err = |m: String| format!("joint node {name:?}: {m}");
        let (t, r, s) = node.transform().decomposed();
        if Quat::from_array(r).angle_between(Quat::IDENTITY) > 1e-5
            || (Vec3::from(s) - Vec3::ONE).abs().max_element() > 1e-5
        {
            return Err(err(
                "joint nodes must not rotate or scale (rest frames are parallel)".into(),
            ));
        }
        let kind = match jx.get("type").and_then(Value::as_str) {
            Some("free") => JointKind::Free,
            Some("spherical") => JointKind::Spherical,
            Some("fixed") => JointKind::Fixed,
            Some("revolute") => {
                let lower = f32_of(jx, "lower").map_err(err)?;
                let upper = f32_of(jx, "upper").map_err(err)?;
                JointKind::Revolute {
                    axis: vec3_of(jx, "axis").map_err(err)?,
                    lower: if lower.is_nan() {
                        f32::NEG_INFINITY
                    } else {
                        lower
                    },
                    upper: if upper.is_nan() { f32::INFINITY } else { upper },
                }
            }
            other => return Err(err(format!("unknown joint type {other:?}"))),
        };
        let bx = x.get("body").ok_or_else(|| err("missing body".into()))?;
        let shapes = node_shapes(&node)?;
        let body = Body {
            mass: f32_of(bx, "mass").map_err(err)?,
            com: vec3_of(bx, "com").map_err(err)?,
            shapes,
        };
        let me = joints.len();
        joints.push((
            node.index(),
            parent_joint,
            Joint {
                name,
                parent: parent_joint,
                offset: Vec3::from(t),
                kind,
                body,
            },
        ));
        let mut kids: Vec<_> = node.children().map(|c| (c, Some(me))).collect();
        kids.reverse();
        stack.extend(kids);
    }
    let out = ordered(joints)?;
    Humanoid::new(out).map_err(|e| e.to_string())
}

/// The collision shapes of a joint node: its children with physdiff `shape` extras.
fn node_shapes(node: &gltf::Node) -> std::result::Result<Vec<Shape>, String> {
    let mut shapes = Vec::new();
    for c in node.children() {
        let Some(sx) = physdiff_extras(c.extras()).and_then(|v| v.get("shape").cloned()) else {
            continue;
        };
        let cname = c.name().unwrap_or("").to_string();
        let serr = |m: String| format!("shape node {cname:?}: {m}");
        let geometry = match sx.get("type").and_then(Value::as_str) {
            Some("sphere") => Geometry::Sphere {
                radius: f32_of(&sx, "radius").map_err(serr)?,
            },
            Some("capsule") => Geometry::Capsule {
                radius: f32_of(&sx, "radius").map_err(serr)?,
                half_height: f32_of(&sx, "half_height").map_err(serr)?,
            },
            Some("box") => Geometry::Cuboid {
                half_extents: vec3_of(&sx, "half_extents").map_err(serr)?,
            },
            other => return Err(serr(format!("unknown shape type {other:?}"))),
        };
        let (ct, cr, _) = c.transform().decomposed();
        shapes.push(Shape {
            geometry,
            body_from_shape: Iso3::new(Quat::from_array(cr).normalize(), Vec3::from(ct)),
        });
    }
    Ok(shapes)
}

/// The joints in node order (the writer's order) as long as parents come first, each parent an
/// index into the result; `joints` holds (node index, parent position in `joints`, joint).
fn ordered(joints: Vec<(usize, Option<usize>, Joint)>) -> std::result::Result<Vec<Joint>, String> {
    let mut order: Vec<usize> = (0..joints.len()).collect();
    order.sort_by_key(|&k| joints[k].0);
    let mut placed: Vec<usize> = Vec::new(); // positions in `joints`, in final order
    while placed.len() < order.len() {
        let before = placed.len();
        for &k in &order {
            if !placed.contains(&k) && joints[k].1.is_none_or(|p| placed.contains(&p)) {
                placed.push(k);
            }
        }
        if placed.len() == before {
            return Err("joint tree has a cycle".into());
        }
    }
    Ok(placed
        .iter()
        .map(|&k| {
            let mut jt = joints[k].2.clone();
            jt.parent = joints[k]
                .1
                .and_then(|p| placed.iter().position(|&q| q == p));
            jt
        })
        .collect())
}
