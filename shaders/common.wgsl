// Shared declarations of the 3D pipelines. Each pipeline's file is appended to this one.
// Rust twins: `scene::Vertex` and `render::Uniforms` (same field order and sizes).

struct Uniforms {
    view_proj: mat4x4<f32>,
    // Direction towards the light, world frame (w unused).
    light_dir: vec4<f32>,
    // Camera position, world frame (w unused).
    eye: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct Vertex {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) color: vec4<f32>,
    @location(2) world: vec3<f32>,
};

// The vertex stage of both pipelines.
@vertex
fn vs_main(v: Vertex) -> VsOut {
    var out: VsOut;
    out.clip = u.view_proj * vec4<f32>(v.position, 1.0);
    out.normal = v.normal;
    out.color = v.color;
    out.world = v.position;
    return out;
}
