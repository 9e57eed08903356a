// Lit, depth-tested, opaque triangles: a key light, a fill from below and a rim of specular.
// Only front faces reach this stage (back faces are culled), so the normal faces the camera.

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let to_eye = normalize(u.eye.xyz - in.world);
    let l = normalize(u.light_dir.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let fill = 0.25 * max(dot(n, -l), 0.0);
    let h = normalize(l + to_eye);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.25;
    let c = in.color.rgb * (0.45 + 0.60 * diffuse + fill) + vec3<f32>(spec);
    return vec4<f32>(c, in.color.a);
}
