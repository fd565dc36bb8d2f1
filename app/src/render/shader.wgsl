// The character's shapes, and the sky and ground of a view, lit by one directional light.
//
// The sky and the ground are one full-viewport triangle (vs_sky/fs_sky): every pixel of a view is
// shaded once, by ray-casting the plane y = 0 (a CPU renderer pays per shaded pixel, so the view
// has no background fill under it and no ground mesh over it). Instance colour alpha: 1 = a body
// shape, 0.3 = a ghost.
struct Uniforms {
    view_proj: mat4x4<f32>,
    world_from_clip: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
};
@group(0) @binding(0) var<uniform> u: Uniforms;

struct VertexIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

// A vertex at `pos` with `normal` placed by `model`, in `color`.
fn placed(model: mat4x4<f32>, pos: vec3<f32>, normal: vec3<f32>, color: vec4<f32>) -> VertexOut {
    let world = model * vec4<f32>(pos, 1.0);
    var out: VertexOut;
    out.clip = u.view_proj * world;
    out.world = world.xyz;
    out.normal = (model * vec4<f32>(normal, 0.0)).xyz;
    out.color = color;
    return out;
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    return placed(mat4x4<f32>(v.m0, v.m1, v.m2, v.m3), v.pos, v.normal, v.color);
}

// The mannequin (render/skinned.rs): linear blend skinning, v' = sum_i w_i J[base + j_i] v, with
// J = world_from_body(pose) * body_from_world(bind) for each drawn body's joints.
struct Joints {
    m: array<mat4x4<f32>, 256>,
};
@group(1) @binding(0) var<uniform> joints: Joints;

struct SkinIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) joint: vec4<u32>,
    @location(3) weight: vec4<f32>,
    @location(4) base: u32,
    @location(5) color: vec4<f32>,
};

@vertex
fn vs_skinned(v: SkinIn) -> VertexOut {
    let j = vec4<u32>(v.base) + v.joint;
    let model = joints.m[j.x] * v.weight.x + joints.m[j.y] * v.weight.y
        + joints.m[j.z] * v.weight.z + joints.m[j.w] * v.weight.w;
    return placed(model, v.pos, v.normal, v.color);
}

@fragment
fn fs_main(v: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(v.normal);
    let l = normalize(u.light.xyz);
    let view = normalize(u.eye.xyz - v.world);
    let diffuse = max(dot(n, l), 0.0);
    let rim = pow(1.0 - max(dot(n, view), 0.0), 3.0) * 0.15;
    var c = v.color.rgb * (0.38 + 0.62 * diffuse) + vec3<f32>(rim);
    // Below the ground (deeper than the metrics' 5 mm band): tinted red.
    if (v.world.y < -0.005) {
        c = mix(c, vec3<f32>(0.95, 0.05, 0.05), 0.85);
    }
    return vec4<f32>(c, v.color.a);
}

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    // The pixel's ray as two homogeneous world points (near and far plane): homogeneous
    // coordinates interpolate linearly across the screen, so one divide per pixel recovers them.
    @location(0) near: vec4<f32>,
    @location(1) far: vec4<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    // One triangle covering the viewport: (-1,-1), (3,-1), (-1,3).
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    var out: SkyOut;
    out.clip = vec4<f32>(xy, 1.0, 1.0);
    out.near = u.world_from_clip * vec4<f32>(xy, 0.0, 1.0);
    out.far = u.world_from_clip * vec4<f32>(xy, 1.0, 1.0);
    return out;
}

const SKY: vec3<f32> = vec3<f32>(0.93, 0.94, 0.96);
const GROUND: vec3<f32> = vec3<f32>(0.86, 0.87, 0.89);

@fragment
fn fs_sky(v: SkyOut) -> @location(0) vec4<f32> {
    let a = v.near.xyz / v.near.w;
    let d = v.far.xyz / v.far.w - a;
    // The ray a + s d meets y = 0 at s = -a.y / d.y, in front of the eye when s > 0.
    // Derivatives (fwidth) need uniform control flow: everything is computed, then selected.
    let s = -a.y / min(d.y, -1e-6);
    let w = a + s * d;
    // 1 m grid lines, 0.25 m fine lines (one pixel wide at any distance), fading into the sky.
    let p = w.xz;
    let fw = max(fwidth(p), vec2<f32>(1e-4));
    let g1 = abs(fract(p - 0.5) - 0.5) / fw;
    let g4 = abs(fract(p * 4.0 - 0.5) - 0.5) / (fw * 4.0);
    let major = 1.0 - min(min(g1.x, g1.y), 1.0);
    let minor = 1.0 - min(min(g4.x, g4.y), 1.0);
    var c = GROUND;
    c = mix(c, c * 0.8, minor * 0.5);
    c = mix(c, c * 0.55, major);
    let dist = length(w - u.eye.xyz);
    c = mix(c, SKY, clamp((dist - 8.0) / 20.0, 0.0, 1.0));
    return vec4<f32>(select(SKY, c, d.y < 0.0 && s > 0.0), 1.0);
}
