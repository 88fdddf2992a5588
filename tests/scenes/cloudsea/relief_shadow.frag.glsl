// relief_self_shadow over the step map (step_height.frag.glsl). Column i: the floor point
// u = 0.5 + 0.5 (i + 0.5) / width (v = 0.5), at distance 0.5 (i + 0.5) / width from the wall.
// Row j: light in the x-z plane with tan(elevation from the normal) = 0.25 + 2 (j + 0.5) / height,
// toward -u (over the wall) when light_side < 0, toward +u (away from it) when > 0.
// r = lit fraction on the floor (hit depth 1), g = lit fraction on the wall top (hit depth 0).
#include "lib/relief.glsl"

void main() {
    float u = 0.5 + 0.5 * gl_FragCoord.x / iResolution.x;
    float tan_elevation = 0.25 + 2.0 * gl_FragCoord.y / iResolution.y;
    vec3 light_ts = normalize(vec3(light_side * tan_elevation, 0.0, 1.0));
    float floor_lit = relief_self_shadow(height, vec2(u, 0.5), 1.0, light_ts, depth_uv, shadow_steps, 8.0);
    float wall_lit = relief_self_shadow(height, vec2(u - 0.5, 0.5), 0.0, light_ts, depth_uv, shadow_steps, 8.0);
    fragColor = vec4(floor_lit, wall_lit, 0.0, 1.0);
}
