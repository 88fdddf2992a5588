// Bakes the 2D weather map (paper sec. 3.2.2): R, G coverage, B peak height, A density, tileable.
// With bake_weather = false nothing is written, so a map loaded with --texture weather=FILE stays.
#include "lib/common.glsl"
#include "lib/worley.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (!bake_weather || any(greaterThanEqual(texel, uImageSize.xy))) return;
    // A 2D slice (z = 0.5) of tileable 3D noise is tileable in x and y.
    vec3 p = vec3((vec2(texel) + 0.5) / vec2(uImageSize.xy), 0.5);
    uint salt = uint(seed) * 64u + 40u;
    float large = perlinWorley(perlinFbm01(p, 4, 4, salt), worleyFbm(p, 3, salt + 1u));
    float patches = perlinWorley(perlinFbm01(p, 8, 3, salt + 4u), worleyFbm(p, 6, salt + 5u));
    float coverage_r = clamp(remap(large, 0.5, 0.85, 0.0, 1.0), 0.0, 1.0);
    float coverage_g = clamp(remap(patches, 0.35, 0.8, 0.0, 1.0), 0.0, 1.0);
    float peak = mix(0.45, 1.0, perlinFbm01(p, 2, 2, salt + 8u));
    float density = mix(0.5, 1.0, perlinFbm01(p, 3, 2, salt + 10u));
    imageStore(weather, texel, vec4(coverage_r, coverage_g, peak, density));
}
