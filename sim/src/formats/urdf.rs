//! Reads a humanoid from a URDF file (the importer behind `assets/humanoid.glb`).
//!
//! Supported: links with `<inertial>` (mass, origin) and `<collision>` (sphere, capsule, box) and
//! joints of type `fixed`, `revolute`, `continuous` and pybullet's `spherical`; a global scale as
//! pybullet's `globalScaling` (lengths scale, masses do not). A massless dummy base link welded to
//! a single child (DeepMimic's `base`) is dropped: that child becomes the free root. Joint origins
//! must not rotate (joint frames parallel to their parent's at rest), as in DeepMimic's humanoid.

use std::collections::HashMap;
use std::path::Path;

use glam::{EulerRot, Quat, Vec3};

use crate::error::{Result, SimError};
use crate::humanoid::{Body, Geometry, Humanoid, Iso3, Joint, JointKind, Shape};

struct UrdfJoint {
    name: String,
    kind: String,
    parent: String,
    child: String,
    xyz: Vec3,
    rpy: Vec3,
    axis: Vec3,
    limit: Option<(f32, f32)>,
}

/// The largest URDF read (DeepMimic's is 16 KB).
pub(crate) const MAX_URDF_BYTES: u64 = 4 << 20;

/// Parses a URDF file; see the module docs for what is supported.
pub fn load_urdf(path: &Path, scale: f32) -> Result<Humanoid> {
    let bytes = super::limited::read_limited(path, MAX_URDF_BYTES)?;
    let text = String::from_utf8_lossy(&bytes);
    parse_urdf(text.trim_end_matches(['\0', ' ', '\n', '\r', '\t']), scale)
        .map_err(|m| SimError::format(path, m))
}

/// The deepest element nesting read (a URDF nests 4 deep; the XML parser recurses per level).
pub(crate) const MAX_XML_DEPTH: usize = 64;

/// An error if elements nest deeper than `max` (`<x` opens, `</` and `/>` close; a conservative
/// count that ignores comments and CDATA, so it may refuse before the parser would).
fn check_xml_depth(text: &str, max: usize) -> std::result::Result<(), String> {
    let b = text.as_bytes();
    let mut depth = 0usize;
    for i in 0..b.len() {
        match (b[i], b.get(i + 1)) {
            (b'<', Some(b'/')) => depth = depth.saturating_sub(1),
            (b'<', Some(c)) if !matches!(c, b'?' | b'!') => {
                depth += 1;
                if depth > max {
                    return Err(format!("elements nest deeper than {max}"));
                }
            }
            (b'/', Some(b'>')) => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

fn vec3(s: Option<&str>, default: Vec3) -> std::result::Result<Vec3, String> {
    let Some(s) = s else { return Ok(default) };
    let v: Vec<f32> = s
        .split_whitespace()
        .map(|t| t.parse::<f32>().map_err(|_| format!("bad number {t:?}")))
        .collect::<std::result::Result<_, _>>()?;
    match v[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("expected three finite numbers, got {s:?}")),
    }
}

fn num(node: roxmltree::Node, attr: &str) -> std::result::Result<f32, String> {
    let s = node
        .attribute(attr)
        .ok_or_else(|| format!("<{}> lacks {attr}", node.tag_name().name()))?;
    s.trim()
        .parse::<f32>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            format!(
                "<{}> {attr}={s:?} is not a finite number",
                node.tag_name().name()
            )
        })
}

fn child<'a>(node: roxmltree::Node<'a, 'a>, tag: &str) -> Option<roxmltree::Node<'a, 'a>> {
    node.children().find(|c| c.has_tag_name(tag))
}

fn origin(node: roxmltree::Node, scale: f32) -> std::result::Result<(Vec3, Vec3), String> {
    match child(node, "origin") {
        None => Ok((Vec3::ZERO, Vec3::ZERO)),
        Some(o) => Ok((
            vec3(o.attribute("xyz"), Vec3::ZERO)? * scale,
            vec3(o.attribute("rpy"), Vec3::ZERO)?,
        )),
    }
}

/// URDF's fixed-axis roll, pitch, yaw: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
fn rpy_quat(rpy: Vec3) -> Quat {
    Quat::from_euler(EulerRot::ZYX, rpy.z, rpy.y, rpy.x)
}

fn parse_body(link: roxmltree::Node, scale: f32) -> std::result::Result<Body, String> {
    let (mass, com) = match child(link, "inertial") {
        Some(inertial) => {
            let m = child(inertial, "mass").ok_or("<inertial> without <mass>")?;
            (num(m, "value")?, origin(inertial, scale)?.0)
        }
        None => (0.0, Vec3::ZERO),
    };
    let mut shapes = Vec::new();
    for col in link.children().filter(|c| c.has_tag_name("collision")) {
        let (xyz, rpy) = origin(col, scale)?;
        let geom = child(col, "geometry").ok_or("<collision> without <geometry>")?;
        let g = geom
            .children()
            .find(|c| c.is_element())
            .ok_or("empty <geometry>")?;
        let mut rotation = rpy_quat(rpy);
        let geometry = match g.tag_name().name() {
            "sphere" => Geometry::Sphere {
                radius: num(g, "radius")? * scale,
            },
            "capsule" => {
                // URDF capsules run along their Z axis; ours along Y: rotate Y onto Z.
                rotation *= Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
                Geometry::Capsule {
                    radius: num(g, "radius")? * scale,
                    half_height: 0.5 * num(g, "length")? * scale,
                }
            }
            "box" => Geometry::Cuboid {
                half_extents: vec3(g.attribute("size"), Vec3::ZERO)? * 0.5 * scale,
            },
            other => return Err(format!("unsupported collision geometry <{other}>")),
        };
        shapes.push(Shape {
            geometry,
            body_from_shape: Iso3::new(rotation.normalize(), xyz),
        });
    }
    Ok(Body { mass, com, shapes })
}

fn joint_kind(j: &UrdfJoint) -> std::result::Result<JointKind, String> {
    if j.rpy.abs().max_element() > 1e-6 {
        return Err(format!(
            "joint {}: rotated joint origins are not supported",
            j.name
        ));
    }
    Ok(match j.kind.as_str() {
        "fixed" => JointKind::Fixed,
        "spherical" => JointKind::Spherical,
        "revolute" | "continuous" => {
            let (lower, upper) = match (j.kind.as_str(), j.limit) {
                ("revolute", Some(l)) => l,
                ("revolute", None) => {
                    return Err(format!("joint {}: revolute without <limit>", j.name));
                }
                _ => (-f32::INFINITY, f32::INFINITY),
            };
            if j.axis.length() < 1e-6 {
                return Err(format!("joint {}: zero axis", j.name));
            }
            JointKind::Revolute {
                axis: j.axis.normalize(),
                lower,
                upper,
            }
        }
        other => return Err(format!("joint {}: unsupported type {other}", j.name)),
    })
}

fn parse_urdf(text: &str, scale: f32) -> std::result::Result<Humanoid, String> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(format!("scale must be positive, got {scale}"));
    }
    check_xml_depth(text, MAX_XML_DEPTH)?;
    let doc = roxmltree::Document::parse(text).map_err(|e| format!("not valid XML: {e}"))?;
    let robot = doc.root_element();
    let mut bodies = HashMap::new();
    let mut link_order = Vec::new();
    for link in robot.children().filter(|c| c.has_tag_name("link")) {
        let name = link
            .attribute("name")
            .ok_or("<link> without name")?
            .to_string();
        bodies.insert(
            name.clone(),
            parse_body(link, scale).map_err(|e| format!("link {name}: {e}"))?,
        );
        link_order.push(name);
    }
    let mut joints = Vec::new();
    for j in robot.children().filter(|c| c.has_tag_name("joint")) {
        let name = j
            .attribute("name")
            .ok_or("<joint> without name")?
            .to_string();
        let link_of = |tag: &str| -> std::result::Result<String, String> {
            child(j, tag)
                .and_then(|c| c.attribute("link"))
                .map(str::to_string)
                .ok_or_else(|| format!("joint {name} lacks <{tag} link=..>"))
        };
        let (xyz, rpy) = origin(j, scale)?;
        let limit = match child(j, "limit") {
            Some(l) => Some((num(l, "lower")?, num(l, "upper")?)),
            None => None,
        };
        let axis = child(j, "axis")
            .map(|a| vec3(a.attribute("xyz"), Vec3::X))
            .transpose()?;
        joints.push(UrdfJoint {
            kind: j
                .attribute("type")
                .ok_or_else(|| format!("joint {name} has no type"))?
                .to_string(),
            parent: link_of("parent")?,
            child: link_of("child")?,
            name,
            xyz,
            rpy,
            axis: axis.unwrap_or(Vec3::X),
            limit,
        });
    }
    // The root link: the one that is nobody's child.
    let roots: Vec<&String> = link_order
        .iter()
        .filter(|l| !joints.iter().any(|j| &j.child == *l))
        .collect();
    let [root] = roots[..] else {
        return Err(format!("expected one root link, found {}", roots.len()));
    };
    let mut root = root.clone();
    // Drop a massless, shapeless dummy base welded to exactly one child.
    let from_root: Vec<&UrdfJoint> = joints.iter().filter(|j| j.parent == root).collect();
    if let (Some(b), [only]) = (bodies.get(&root), &from_root[..])
        && b.mass < 1e-3
        && b.shapes.is_empty()
        && only.kind == "fixed"
        && only.xyz == Vec3::ZERO
        && only.rpy == Vec3::ZERO
    {
        root = only.child.clone();
    }
    let take_body = |bodies: &mut HashMap<String, Body>, l: &str| {
        bodies
            .remove(l)
            .ok_or_else(|| format!("link {l} is not defined (or used twice)"))
    };
    let mut out = vec![Joint {
        name: root.clone(),
        parent: None,
        offset: Vec3::ZERO,
        kind: JointKind::Free,
        body: take_body(&mut bodies, &root)?,
    }];
    let mut links = vec![root];
    // Place joints in file order (DeepMimic's order), deferring any whose parent is not placed yet.
    let mut pending: Vec<&UrdfJoint> = joints.iter().filter(|j| links[0] != j.child).collect();
    while !pending.is_empty() {
        let before = pending.len();
        let mut rest = Vec::new();
        for j in pending {
            let Some(k) = links.iter().position(|l| *l == j.parent) else {
                rest.push(j);
                continue;
            };
            out.push(Joint {
                name: j.name.clone(),
                parent: Some(k),
                offset: j.xyz,
                kind: joint_kind(j)?,
                body: take_body(&mut bodies, &j.child)?,
            });
            links.push(j.child.clone());
        }
        if rest.len() == before {
            return Err(format!(
                "joint {} is not connected to the root",
                rest[0].name
            ));
        }
        pending = rest;
    }
    Humanoid::new(out).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_xml_is_an_error_not_a_panic() {
        assert!(parse_urdf("<robot><link name='a'>", 1.0).is_err());
        assert!(parse_urdf("<robot><link name='a'/><link name='b'/></robot>", 1.0).is_err());
    }
}
