//! A small writer of binary glTF 2.0 (`.glb`) on the `gltf` crate's JSON types: one buffer, views
//! aligned to 4 bytes, accessors with the bounds the validator asks for.

use std::borrow::Cow;

use gltf::json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use crate::error::{Result, SimError};
use crate::mesh::TriMesh;

/// Collects the JSON document and the binary chunk of one `.glb` file.
#[derive(Debug, Default)]
pub(crate) struct GlbBuilder {
    /// The document; push nodes, meshes, materials, scenes and animations into it.
    pub root: json::Root,
    bin: Vec<u8>,
}

/// A JSON value as glTF `extras`.
pub fn extras(value: &serde_json::Value) -> json::Extras {
    serde_json::value::to_raw_value(value).ok()
}

impl GlbBuilder {
    /// An empty document whose asset names `generator`.
    pub fn new(generator: &str) -> Self {
        let mut b = Self::default();
        b.root.asset = json::Asset {
            generator: Some(generator.to_string()),
            version: "2.0".to_string(),
            ..Default::default()
        };
        b
    }

    /// Appends raw bytes as a buffer view (padded to 4 bytes).
    pub(crate) fn push_view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            extensions: None,
            extras: None,
            name: None,
            target: target.map(Valid),
        })
    }

    /// An accessor over tightly packed `f32` elements of `type_` (`n` components each), with its
    /// component-wise min and max when `bounds` is set (required for positions and animation input).
    pub(crate) fn push_f32(
        &mut self,
        data: &[f32],
        type_: json::accessor::Type,
        bounds: bool,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let n = type_.multiplicity();
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.push_view(&bytes, target);
        let (min, max) = if bounds {
            let mut lo = vec![f32::INFINITY; n];
            let mut hi = vec![f32::NEG_INFINITY; n];
            for el in data.chunks(n) {
                for k in 0..n {
                    lo[k] = lo[k].min(el[k]);
                    hi[k] = hi[k].max(el[k]);
                }
            }
            (Some(json::Value::from(lo)), Some(json::Value::from(hi)))
        } else {
            (None, None)
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(data.len() / n),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: None,
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A mesh of one triangle primitive with positions, normals, `u32` indices and `material`.
    pub(crate) fn push_mesh(
        &mut self,
        mesh: &TriMesh,
        material: Option<json::Index<json::Material>>,
        name: &str,
    ) -> json::Index<json::Mesh> {
        use json::buffer::Target;
        let pos: Vec<f32> = mesh.positions.iter().flatten().copied().collect();
        let nrm: Vec<f32> = mesh.normals.iter().flatten().copied().collect();
        let positions = self.push_f32(
            &pos,
            json::accessor::Type::Vec3,
            true,
            Some(Target::ArrayBuffer),
        );
        let normals = self.push_f32(
            &nrm,
            json::accessor::Type::Vec3,
            false,
            Some(Target::ArrayBuffer),
        );
        let idx: Vec<u8> = mesh.indices.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.push_view(&idx, Some(Target::ElementArrayBuffer));
        let indices = self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(mesh.indices.len()),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::U32,
            )),
            extensions: None,
            extras: None,
            type_: Valid(json::accessor::Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        });
        let mut attributes = std::collections::BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), positions);
        attributes.insert(Valid(json::mesh::Semantic::Normals), normals);
        self.root.push(json::Mesh {
            extensions: None,
            extras: None,
            name: Some(name.to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: None,
                indices: Some(indices),
                material,
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }

    /// A plain PBR material of one colour (linear RGBA).
    pub(crate) fn push_material(
        &mut self,
        name: &str,
        rgba: [f32; 4],
    ) -> json::Index<json::Material> {
        self.root.push(json::Material {
            name: Some(name.to_string()),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(rgba),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.8),
                ..Default::default()
            },
            ..Default::default()
        })
    }

    /// The finished file's bytes.
    pub fn finish(mut self) -> Result<Vec<u8>> {
        if !self.bin.is_empty() {
            self.root.buffers = vec![json::Buffer {
                byte_length: USize64::from(self.bin.len()),
                extensions: None,
                extras: None,
                name: None,
                uri: None,
            }];
        }
        let mut text = json::serialize::to_string(&self.root)
            .map_err(|e| SimError::Invalid(format!("glTF serialisation: {e}")))?;
        while text.len() % 4 != 0 {
            text.push(' ');
        }
        let length = 12
            + 8
            + text.len()
            + if self.bin.is_empty() {
                0
            } else {
                8 + self.bin.len()
            };
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header {
                magic: *b"glTF",
                version: 2,
                length: u32::try_from(length)
                    .map_err(|_| SimError::Invalid("glTF file over 4 GiB".into()))?,
            },
            json: Cow::Owned(text.into_bytes()),
            bin: if self.bin.is_empty() {
                None
            } else {
                Some(Cow::Owned(self.bin))
            },
        };
        glb.to_vec()
            .map_err(|e| SimError::Invalid(format!("glTF binary: {e}")))
    }
}
