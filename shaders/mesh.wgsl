// Lit, depth-tested triangles: a key light, a fill from below and a rim of specular.

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    let to_eye = normalize(u.eye.xyz - in.world);
    // Two-sided: light the face turned towards the camera.
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let l = normalize(u.light_dir.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let fill = 0.25 * max(dot(n, -l), 0.0);
    let h = normalize(l + to_eye);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.25;
    let c = in.color.rgb * (0.45 + 0.60 * diffuse + fill) + vec3<f32>(spec);
    return vec4<f32>(c, in.color.a);
}
