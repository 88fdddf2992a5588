// Farm test: a bake that reads iTime, so where (and when) it runs matters: never shipped.
layout(local_size_x = 2, local_size_y = 2) in;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, uImageSize.xy))) return;
    imageStore(clock, p, vec4(fract(iTime * 0.37 + 0.1), 0.0, 0.0, 1.0));
}
