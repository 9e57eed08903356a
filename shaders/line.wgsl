// Unlit lines (the line of action), depth-tested.

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return in.color;
}
