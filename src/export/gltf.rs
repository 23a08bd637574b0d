//! `flight.glb`: the flight as an animated glTF 2.0 binary, for Blender or any glTF viewer.
//!
//! Node hierarchy (glTF units are metres and seconds):
//! - node 0, `world`: rotates the model's z-up world into glTF's y-up (−90° about x: model z →
//!   glTF y, model y → glTF −z);
//! - one node per body, named after it, child of its parent body's node (the root body's under
//!   `world`), its local transform the body's pose in its parent's frame (for the root: in the
//!   world): translation = position of the body origin, rotation = body → parent. Massless
//!   intermediate bodies of joint sequences are nodes too, without a mesh;
//! - per feather, a node `<feather>` (see [`feather_names`]) under its body's node at the feather
//!   root, rotated to the shaft frame (x = shaft e, y = n × e, z = vane normal n, from
//!   [`feather_frames`] at the sample's q and twist), and a chain of its vane segments
//!   `<feather>/seg<i>`: segment 0 at the feather root, segment i at distance ℓ = L/m along the
//!   x axis of segment i − 1, each rotated by its bend θ_i about −y (e_i = cos Θ_i e + sin Θ_i n,
//!   Θ_i = Σ_{k≤i} θ_k, as [`crate::aero`]'s vane segments).
//!
//! Meshes: a body's shape ([`Shape`]: box; ellipsoid and capsule as UV spheres) placed at its
//! centre of mass; a body with mass but no shape gets the solid ellipsoid of its inertia; a vane
//! segment is a flat ℓ × w quad in the shaft–trailing plane, its centre δ = (½ − κ)·w behind the
//! shaft toward the trailing side. Materials are double-sided, without normals (viewers shade
//! flat).
//!
//! Animation `flight`: translation and rotation of every body node, rotation of every feather
//! and vane-segment node, LINEAR interpolation, times in seconds from the first sample
//! (t − t_0), sampled at [`GltfOptions::frame_rate`]. Quaternion signs are kept continuous from
//! frame to frame, so interpolation takes the short way.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use crate::aero::{FeatherFrame, FeatherState, Feathers, feather_frames};
use crate::model::{Model, Shape};
use crate::reference::{Kinematics, Mechanism, kinematics};

use super::ExportError;
use super::record::{FlightRecord, feather_names, same_hemisphere};

/// Settings of the glTF export.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfOptions {
    /// Animation frames per second of flight time, Hz: the samples kept are the first, then each
    /// one at least 1/frame_rate after the previous kept one, and the last. Default 100.
    pub frame_rate: f64,
}

impl Default for GltfOptions {
    fn default() -> Self {
        Self { frame_rate: 100.0 }
    }
}

/// Rotation taking the model's z-up world to glTF's y-up one: −90° about x, as [x, y, z, w].
const Z_UP_TO_Y_UP: [f32; 4] = [
    -std::f32::consts::FRAC_1_SQRT_2,
    0.0,
    0.0,
    std::f32::consts::FRAC_1_SQRT_2,
];

/// Latitude bands and longitude slices of the UV spheres (odd bands: no ring on the equator, so
/// a capsule's two halves separate cleanly).
const SPHERE_BANDS: usize = 7;
const SPHERE_SLICES: usize = 12;

/// The glTF binary of `record` (checked against `model` and `feathers`).
pub fn flight_glb(
    model: &Model,
    feathers: &Feathers<f64>,
    record: &FlightRecord,
    opts: &GltfOptions,
) -> Result<Vec<u8>, ExportError> {
    record.check(model, feathers)?;
    if !(opts.frame_rate.is_finite() && opts.frame_rate > 0.0) {
        return Err(ExportError::Record(format!(
            "glTF frame rate must be positive, not {} Hz",
            opts.frame_rate
        )));
    }
    let mut b = Builder::default();
    let frames = select_frames(record, opts.frame_rate);
    let anim = animate(model, feathers, record, &frames);
    let nb = model.bodies.len();
    let names = feather_names(model, feathers);

    let bone = b.material("bone", [0.55, 0.45, 0.35, 1.0]);
    let vane = b.material("feather", [0.85, 0.82, 0.75, 1.0]);

    // Node indices: world 0, bodies 1..=nb, then per feather its root and its segments.
    let body_node = |i: usize| 1 + i as u32;
    let mut feather_node = Vec::with_capacity(feathers.feathers.len());
    let mut next = 1 + nb as u32;
    for f in &feathers.feathers {
        feather_node.push(next);
        next += 1 + f.seg_count as u32;
    }

    let mut nodes = vec![json::Node {
        name: Some("world".into()),
        rotation: Some(json::scene::UnitQuaternion(Z_UP_TO_Y_UP)),
        ..Default::default()
    }];
    for (i, body) in model.bodies.iter().enumerate() {
        let mesh = body_mesh(body).map(|(pos, idx)| b.mesh(&body.name, &pos, &idx, bone));
        nodes.push(json::Node {
            name: Some(body.name.clone()),
            mesh,
            translation: Some(anim.body_pos[0][i]),
            rotation: Some(json::scene::UnitQuaternion(anim.body_rot[0][i])),
            ..Default::default()
        });
        match body.parent {
            Some(p) => add_child(&mut nodes[body_node(p) as usize], body_node(i)),
            None => add_child(&mut nodes[0], body_node(i)),
        }
    }
    for (j, f) in feathers.feathers.iter().enumerate() {
        let ell = f.length / f.seg_count as f64;
        let (pos, idx) = vane_quad(ell, f.width, f.side * f.vane_offset);
        let mesh = b.mesh(&names[j], &pos, &idx, vane);
        let root = feather_node[j];
        add_child(&mut nodes[body_node(f.body) as usize], root);
        nodes.push(json::Node {
            name: Some(names[j].clone()),
            translation: Some(f32x3(&f.root)),
            rotation: Some(json::scene::UnitQuaternion(anim.feather_rot[0][j])),
            children: Some(vec![json::Index::new(root + 1)]),
            ..Default::default()
        });
        for i in 0..f.seg_count {
            let k = f.seg_start + i;
            nodes.push(json::Node {
                name: Some(format!("{}/seg{i}", names[j])),
                mesh: Some(mesh),
                translation: (i > 0).then_some([ell as f32, 0.0, 0.0]),
                rotation: Some(json::scene::UnitQuaternion(anim.segment_rot[0][k])),
                children: (i + 1 < f.seg_count)
                    .then(|| vec![json::Index::new(root + 2 + i as u32)]),
                ..Default::default()
            });
        }
    }

    // Animation: one shared time accessor, one sampler per animated property.
    let t0 = record.samples[frames[0]].t;
    let times: Vec<f32> = frames
        .iter()
        .map(|&k| (record.samples[k].t - t0) as f32)
        .collect();
    let input = b.accessor(&times, json::accessor::Type::Scalar, None);
    let mut animation = json::Animation {
        name: Some("flight".into()),
        channels: Vec::new(),
        samplers: Vec::new(),
        extensions: None,
        extras: Default::default(),
    };
    let mut channel = |b: &mut Builder, node: u32, path, values: Vec<f32>, ty| {
        let output = b.accessor(&values, ty, None);
        let sampler = json::Index::push(
            &mut animation.samplers,
            json::animation::Sampler {
                input,
                interpolation: Valid(json::animation::Interpolation::Linear),
                output,
                extensions: None,
                extras: Default::default(),
            },
        );
        animation.channels.push(json::animation::Channel {
            sampler,
            target: json::animation::Target {
                node: json::Index::new(node),
                path: Valid(path),
                extensions: None,
                extras: Default::default(),
            },
            extensions: None,
            extras: Default::default(),
        });
    };
    use json::accessor::Type::{Vec3, Vec4};
    use json::animation::Property::{Rotation, Translation};
    let column3 = |rows: &[Vec<[f32; 3]>], i: usize| rows.iter().flat_map(|r| r[i]).collect();
    let column4 = |rows: &[Vec<[f32; 4]>], i: usize| rows.iter().flat_map(|r| r[i]).collect();
    for i in 0..nb {
        channel(
            &mut b,
            body_node(i),
            Translation,
            column3(&anim.body_pos, i),
            Vec3,
        );
        channel(
            &mut b,
            body_node(i),
            Rotation,
            column4(&anim.body_rot, i),
            Vec4,
        );
    }
    for (j, f) in feathers.feathers.iter().enumerate() {
        let root = feather_node[j];
        channel(&mut b, root, Rotation, column4(&anim.feather_rot, j), Vec4);
        for i in 0..f.seg_count {
            let values = column4(&anim.segment_rot, f.seg_start + i);
            channel(&mut b, root + 1 + i as u32, Rotation, values, Vec4);
        }
    }

    b.root.nodes = nodes;
    b.root.animations.push(animation);
    let scene = b.root.push(json::Scene {
        name: Some(model.name.clone()),
        nodes: vec![json::Index::new(0)],
        extensions: None,
        extras: Default::default(),
    });
    b.root.scene = Some(scene);
    b.root.asset.generator = Some(format!("wingfarm {}", env!("CARGO_PKG_VERSION")));
    b.finish()
}

fn add_child(node: &mut json::Node, child: u32) {
    node.children
        .get_or_insert_with(Vec::new)
        .push(json::Index::new(child));
}

fn f32x3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// [x, y, z, w] of a rotation matrix, on the side of `prev`.
fn quat(r: &Matrix3<f64>, prev: Option<&[f32; 4]>) -> [f32; 4] {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let q = match prev {
        Some(p) => {
            let p = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
                p[3] as f64,
                p[0] as f64,
                p[1] as f64,
                p[2] as f64,
            ));
            same_hemisphere(q, &p)
        }
        None => q,
    };
    [q.i as f32, q.j as f32, q.k as f32, q.w as f32]
}

/// Indices of the samples kept at `rate` Hz: the first, each at least 1/rate after the previous
/// kept one, and the last.
fn select_frames(record: &FlightRecord, rate: f64) -> Vec<usize> {
    let step = 1.0 / rate;
    let s = &record.samples;
    let mut out = vec![0];
    for k in 1..s.len() {
        // The last sample always ends the animation; a kept sample closer than half a frame
        // before it is dropped so the final interval is not tiny.
        if k + 1 == s.len() {
            if s[k].t - s[out[out.len() - 1]].t < 0.5 * step && out.len() > 1 {
                out.pop();
            }
            out.push(k);
        } else if s[k].t - s[out[out.len() - 1]].t >= step * (1.0 - 1e-9) {
            out.push(k);
        }
    }
    out
}

/// Local transforms per frame: bodies (translation, rotation), feather roots and vane segments
/// (rotation).
struct Animated {
    body_pos: Vec<Vec<[f32; 3]>>,
    body_rot: Vec<Vec<[f32; 4]>>,
    feather_rot: Vec<Vec<[f32; 4]>>,
    segment_rot: Vec<Vec<[f32; 4]>>,
}

fn animate(
    model: &Model,
    feathers: &Feathers<f64>,
    record: &FlightRecord,
    frames: &[usize],
) -> Animated {
    let mech = Mechanism::<f64>::new(model);
    let mut kin = Kinematics::new(model.bodies.len());
    let mut state = FeatherState::new(feathers);
    let nf = feathers.feathers.len();
    let mut shaft = vec![FeatherFrame::zero(); nf];
    let mut set_area = vec![Vector3::zeros(); feathers.set_names.len()];
    let mut overlap = vec![0.0; feathers.set_names.len()];
    let mut a = Animated {
        body_pos: Vec::new(),
        body_rot: Vec::new(),
        feather_rot: Vec::new(),
        segment_rot: Vec::new(),
    };
    for &k in frames {
        let s = &record.samples[k];
        kinematics(&mech, &mut kin, &s.q, &s.v);
        state.twist.clone_from(&s.twist);
        feather_frames(
            feathers,
            &state,
            &kin,
            &s.q,
            &mut shaft,
            &mut set_area,
            &mut overlap,
        );
        let prev = |rows: &Vec<Vec<[f32; 4]>>, i: usize| rows.last().map(|r: &Vec<_>| r[i]);
        // The joint transform X_i (parent → body coordinates): body → parent rotation E^T,
        // body origin r in the parent frame.
        let body_rot = (0..model.bodies.len())
            .map(|i| quat(&kin.xform[i].rot.transpose(), prev(&a.body_rot, i).as_ref()))
            .collect();
        a.body_pos
            .push(kin.xform.iter().map(|x| f32x3(&x.pos)).collect());
        a.body_rot.push(body_rot);
        let feather_rot = (0..nf)
            .map(|j| {
                let fr = &shaft[j];
                let r = Matrix3::from_columns(&[fr.shaft, fr.normal.cross(&fr.shaft), fr.normal]);
                quat(&r, prev(&a.feather_rot, j).as_ref())
            })
            .collect();
        a.feather_rot.push(feather_rot);
        // Bend θ about −y of the segment's parent frame.
        let segment_rot = s
            .bend
            .iter()
            .map(|&theta| {
                let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -theta);
                [q.i as f32, q.j as f32, q.k as f32, q.w as f32]
            })
            .collect();
        a.segment_rot.push(segment_rot);
    }
    a
}

type Triangles = (Vec<[f32; 3]>, Vec<u32>);

/// Mesh of a body in its frame, or `None` for a body with nothing to show.
fn body_mesh(body: &crate::model::Body) -> Option<Triangles> {
    let c = body.com;
    match &body.shape {
        Some(Shape::Box { size }) => Some(box_mesh(&c, &(size * 0.5))),
        Some(Shape::Ellipsoid { radii }) => Some(sphere_mesh(&c, radii, 2, 0.0)),
        Some(Shape::Capsule {
            radius,
            length,
            axis,
        }) => Some(sphere_mesh(&c, &Vector3::repeat(*radius), *axis, *length)),
        None if body.mass > 0.0 => {
            // Solid ellipsoid: I_xx = m/5 (b² + c²), … ⇒ a² = 5/(2m) (I_yy + I_zz − I_xx).
            let d = body.inertia.diagonal();
            let sum = d.sum();
            let radii = d.map(|i| (2.5 / body.mass * (sum - 2.0 * i)).max(0.0).sqrt());
            (radii.max() > 0.0).then(|| sphere_mesh(&c, &radii, 2, 0.0))
        }
        None => None,
    }
}

/// An axis-aligned box of half extents `h` centred on `c`.
fn box_mesh(c: &Vector3<f64>, h: &Vector3<f64>) -> Triangles {
    let pos = (0..8)
        .map(|k| {
            let s = |bit: usize| if k & (1 << bit) != 0 { 1.0 } else { -1.0 };
            f32x3(&(c + Vector3::new(s(0) * h.x, s(1) * h.y, s(2) * h.z)))
        })
        .collect();
    // Corner k has bit 0 = +x, bit 1 = +y, bit 2 = +z; two triangles per face, outward (CCW).
    let idx = vec![
        0, 2, 1, 1, 2, 3, // −z
        4, 5, 6, 5, 7, 6, // +z
        0, 1, 4, 1, 5, 4, // −y
        2, 6, 3, 3, 6, 7, // +y
        0, 4, 2, 2, 4, 6, // −x
        1, 3, 5, 3, 7, 5, // +x
    ];
    (pos, idx)
}

/// A UV sphere centred on `c` with semi-axes `radii`, its poles on body axis `pole`; with
/// `stretch` > 0 its two halves move ±stretch/2 apart along that axis (a capsule).
fn sphere_mesh(c: &Vector3<f64>, radii: &Vector3<f64>, pole: usize, stretch: f64) -> Triangles {
    use std::f64::consts::PI;
    let (a, b) = ((pole + 1) % 3, (pole + 2) % 3);
    let point = |lat: f64, lon: f64| {
        let mut u = Vector3::zeros();
        u[pole] = lat.sin();
        u[a] = lat.cos() * lon.cos();
        u[b] = lat.cos() * lon.sin();
        let mut p = u.component_mul(radii);
        p[pole] += 0.5 * stretch * lat.sin().signum();
        f32x3(&(c + p))
    };
    // Vertex 0: south pole, then rings 1 … BANDS − 1 of SLICES vertices, then the north pole.
    let mut pos = vec![point(-PI / 2.0, 0.0)];
    for r in 1..SPHERE_BANDS {
        let lat = -PI / 2.0 + PI * r as f64 / SPHERE_BANDS as f64;
        for s in 0..SPHERE_SLICES {
            pos.push(point(lat, 2.0 * PI * s as f64 / SPHERE_SLICES as f64));
        }
    }
    let north = pos.len() as u32;
    pos.push(point(PI / 2.0, 0.0));
    let n = SPHERE_SLICES as u32;
    let ring = |r: u32, s: u32| 1 + (r - 1) * n + s % n;
    let mut idx = Vec::new();
    for s in 0..n {
        idx.extend([0, ring(1, s + 1), ring(1, s)]);
        for r in 1..SPHERE_BANDS as u32 - 1 {
            let (p, q) = (ring(r, s), ring(r, s + 1));
            let (p2, q2) = (ring(r + 1, s), ring(r + 1, s + 1));
            idx.extend([p, q, q2, p, q2, p2]);
        }
        let top = SPHERE_BANDS as u32 - 1;
        idx.extend([ring(top, s), ring(top, s + 1), north]);
    }
    (pos, idx)
}

/// A vane segment in its node's frame: x ∈ [0, ℓ] along the shaft, y within ±w/2 of `offset`
/// (the vane centre, side·δ along y = n × e), z = 0.
fn vane_quad(ell: f64, width: f64, offset: f64) -> Triangles {
    let (y0, y1) = ((offset - 0.5 * width) as f32, (offset + 0.5 * width) as f32);
    let l = ell as f32;
    let pos = vec![[0.0, y0, 0.0], [l, y0, 0.0], [l, y1, 0.0], [0.0, y1, 0.0]];
    (pos, vec![0, 1, 2, 0, 2, 3])
}

/// The glTF document and its binary buffer being built.
#[derive(Default)]
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    fn material(&mut self, name: &str, rgba: [f32; 4]) -> json::Index<json::Material> {
        self.root.push(json::Material {
            name: Some(name.into()),
            double_sided: true,
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(rgba),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.8),
                ..Default::default()
            },
            ..Default::default()
        })
    }

    /// A buffer view over `bytes` appended to the binary buffer (4-byte aligned).
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// An f32 accessor of `type_` elements with per-component min and max.
    fn accessor(
        &mut self,
        data: &[f32],
        type_: json::accessor::Type,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let n = type_.multiplicity();
        let mut min = vec![f32::INFINITY; n];
        let mut max = vec![f32::NEG_INFINITY; n];
        for e in data.chunks_exact(n) {
            for c in 0..n {
                min[c] = min[c].min(e[c]);
                max[c] = max[c].max(e[c]);
            }
        }
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64((data.len() / n) as u64),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min: Some(serde_json::json!(min)),
            max: Some(serde_json::json!(max)),
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A triangle mesh with `material`.
    fn mesh(
        &mut self,
        name: &str,
        pos: &[[f32; 3]],
        idx: &[u32],
        material: json::Index<json::Material>,
    ) -> json::Index<json::Mesh> {
        use json::buffer::Target::{ArrayBuffer, ElementArrayBuffer};
        let flat: Vec<f32> = pos.iter().flatten().copied().collect();
        let positions = self.accessor(&flat, json::accessor::Type::Vec3, Some(ArrayBuffer));
        let bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ElementArrayBuffer));
        let indices = self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(idx.len() as u64),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::U32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(json::accessor::Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        });
        self.root.push(json::Mesh {
            name: Some(name.into()),
            primitives: vec![json::mesh::Primitive {
                attributes: [(Valid(json::mesh::Semantic::Positions), positions)].into(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
                extensions: None,
                extras: Default::default(),
            }],
            weights: None,
            extensions: None,
            extras: Default::default(),
        })
    }

    /// The GLB container: 12-byte header (magic, version 2, total length), then the JSON chunk
    /// padded with spaces and the BIN chunk padded with zeros, each to a multiple of 4 bytes.
    fn finish(mut self) -> Result<Vec<u8>, ExportError> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root.buffers = vec![json::Buffer {
            byte_length: USize64(self.bin.len() as u64),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        }];
        let mut text = serde_json::to_vec(&self.root)?;
        while !text.len().is_multiple_of(4) {
            text.push(b' ');
        }
        let total = 12 + 8 + text.len() + 8 + self.bin.len();
        let total = u32::try_from(total)
            .map_err(|_| ExportError::Record(format!("glTF binary too large ({total} bytes)")))?;
        let mut out = Vec::with_capacity(total as usize);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&total.to_le_bytes());
        for (chunk, kind) in [(&text, b"JSON"), (&self.bin, b"BIN\0")] {
            out.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
            out.extend_from_slice(kind);
            out.extend_from_slice(chunk);
        }
        Ok(out)
    }
}
