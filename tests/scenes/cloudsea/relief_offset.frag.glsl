// rg: uv offset found by relief mapping; b: hit depth; a: self-shadow toward the view direction mirrored.
// The tangent-space view direction of a pixel: xy = (fragCoord / size * 2 - 1) * 0.65, z = sqrt(1 - |xy|^2).
#include "lib/relief.glsl"

void main() {
    vec2 xy = (gl_FragCoord.xy / iResolution.xy * 2.0 - 1.0) * 0.65;
    vec3 view_ts = vec3(xy, sqrt(1.0 - dot(xy, xy)));
    vec2 uv = vec2(0.5);
    float hit_depth;
    vec2 found = relief_parallax_uv(height, uv, view_ts, depth_uv, min_steps, max_steps, refine_steps, hit_depth);
    float lit = relief_self_shadow(height, found, hit_depth, vec3(-view_ts.xy, view_ts.z), depth_uv, 16, 8.0);
    fragColor = vec4(found - uv, hit_depth, lit);
}
