// Temporal scene, step 1b: the colour range of this frame's fresh samples (sparse.frag.glsl) in the
// 3x3 blocks about each block, at the sparse target's resolution: the lower end, or with RANGE_HIGH
// the upper end (rgb; a unused). The resolve pass clamps reprojected history to it; computed here once
// per block instead of once per output pixel (16 times), the same values.
void main() {
    ivec2 block = ivec2(gl_FragCoord.xy), last = textureSize(sparse, 0) - 1;
#ifdef RANGE_HIGH
    vec3 range = vec3(-1e30);
#else
    vec3 range = vec3(1e30);
#endif
    for (int y = -1; y <= 1; ++y)
        for (int x = -1; x <= 1; ++x) {
            vec3 c = texelFetch(sparse, clamp(block + ivec2(x, y), ivec2(0), last), 0).rgb;
#ifdef RANGE_HIGH
            range = max(range, c);
#else
            range = min(range, c);
#endif
        }
    fragColor = vec4(range, 0.0);
}
