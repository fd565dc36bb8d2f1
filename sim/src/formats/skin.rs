//! The mannequin ([`crate::mannequin`]) as a glTF skin: one mesh node at the scene's root with
//! `POSITION`, `NORMAL`, `JOINTS_0` (unsigned short) and `WEIGHTS_0` (float) in the bind pose,
//! and a skin whose joints are the character's joint nodes (skin joint `i` = humanoid joint `i`)
//! with the inverse bind matrices `body_from_world_j(bind)`. A glTF viewer poses it as the
//! viewer does, `sum_i w_i globalTransform(joint_i) * inverseBindMatrix_i`.

use gltf::json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use super::glb::GlbBuilder;
use crate::mannequin::Mannequin;

/// The mannequin's colour (linear RGBA): a light grey-beige, apart from the left/right colours
/// of the collision shapes.
pub const MANNEQUIN_RGBA: [f32; 4] = [0.72, 0.68, 0.62, 1.0];

/// An accessor of `JOINTS_0`: four `u16` per vertex.
fn push_joints(b: &mut GlbBuilder, m: &Mannequin) -> json::Index<json::Accessor> {
    let bytes: Vec<u8> = m
        .joints
        .iter()
        .flatten()
        .flat_map(|j| j.to_le_bytes())
        .collect();
    let view = b.push_view(&bytes, Some(json::buffer::Target::ArrayBuffer));
    b.root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64::from(m.joints.len()),
        component_type: Valid(json::accessor::GenericComponentType(
            json::accessor::ComponentType::U16,
        )),
        extensions: None,
        extras: None,
        type_: Valid(json::accessor::Type::Vec4),
        min: None,
        max: None,
        name: None,
        normalized: false,
        sparse: None,
    })
}

/// Pushes the mannequin's mesh and skin bound to `joints` (the character's joint nodes, index =
/// joint index) and returns the mesh node, to be put at the scene's root.
pub(crate) fn push_mannequin(
    b: &mut GlbBuilder,
    m: &Mannequin,
    joints: &[json::Index<json::Node>],
    name: &str,
) -> json::Index<json::Node> {
    use json::accessor::Type;
    let material = b.push_material("mannequin", MANNEQUIN_RGBA);
    let mesh = b.push_mesh(&m.mesh, Some(material), name);
    let joint_ids = push_joints(b, m);
    let weights: Vec<f32> = m.weights.iter().flatten().copied().collect();
    let weight_ids = b.push_f32(
        &weights,
        Type::Vec4,
        false,
        Some(json::buffer::Target::ArrayBuffer),
    );
    let attributes = &mut b.root.meshes[mesh.value()].primitives[0].attributes;
    attributes.insert(Valid(json::mesh::Semantic::Joints(0)), joint_ids);
    attributes.insert(Valid(json::mesh::Semantic::Weights(0)), weight_ids);
    let binds: Vec<f32> = m
        .inverse_binds()
        .iter()
        .flat_map(|x| x.to_cols_array())
        .collect();
    let inverse_bind_matrices = Some(b.push_f32(&binds, Type::Mat4, false, None));
    let skin = b.root.push(json::Skin {
        extensions: None,
        extras: None,
        inverse_bind_matrices,
        joints: joints.to_vec(),
        name: Some(name.to_string()),
        skeleton: joints.first().copied(),
    });
    b.root.push(json::Node {
        name: Some(name.to_string()),
        mesh: Some(mesh),
        skin: Some(skin),
        ..Default::default()
    })
}
