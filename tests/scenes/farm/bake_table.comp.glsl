// Farm test: a 2D table from the texel index and `seed` (no time): the same whenever it is baked.
layout(local_size_x = 8, local_size_y = 4) in;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, uImageSize.xy))) return;
    imageStore(table, p, vec4(float(p.x) / 7.0, float(p.y) / 3.0, seed, 1.0));
}
