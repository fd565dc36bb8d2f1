// The character's shapes and the ground, lit by one directional light.
// Instance colour alpha: 1 = a body shape, 2 = the ground (grid drawn here), 0.35 = a ghost.
struct Uniforms {
    view_proj: mat4x4<f32>,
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

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let model = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let world = model * vec4<f32>(v.pos, 1.0);
    var out: VertexOut;
    out.clip = u.view_proj * world;
    out.world = world.xyz;
    out.normal = (model * vec4<f32>(v.normal, 0.0)).xyz;
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(v: VertexOut) -> @location(0) vec4<f32> {
    if (v.color.a > 1.5) {
        // Ground: 1 m grid lines, 0.25 m fine lines, fading with distance.
        let p = v.world.xz;
        let g1 = abs(fract(p - 0.5) - 0.5) / max(fwidth(p), vec2<f32>(1e-4));
        let g4 = abs(fract(p * 4.0 - 0.5) - 0.5) / max(fwidth(p * 4.0), vec2<f32>(1e-4));
        let major = 1.0 - min(min(g1.x, g1.y), 1.0);
        let minor = 1.0 - min(min(g4.x, g4.y), 1.0);
        var c = v.color.rgb;
        c = mix(c, c * 0.8, minor * 0.5);
        c = mix(c, c * 0.55, major);
        let d = length(v.world - u.eye.xyz);
        c = mix(c, vec3<f32>(0.93, 0.94, 0.96), clamp((d - 8.0) / 20.0, 0.0, 1.0));
        return vec4<f32>(c, 1.0);
    }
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
    return vec4<f32>(c, min(v.color.a, 1.0));
}
