// X-Y slices of the baked shape noise at depth slice_depth (paper Fig. 15), four panels left to right:
// R (Perlin-Worley), G and B (Worley fbm at two base frequencies), and the combined shape noise.
#include "lib/common.glsl"

void main() {
    float panel_width = iResolution.x / 4.0;
    int panel = int(gl_FragCoord.x / panel_width);
    vec2 in_panel = vec2(mod(gl_FragCoord.x, panel_width) / panel_width, gl_FragCoord.y / iResolution.y);
    vec4 s = texture(shape, vec3(in_panel * slice_zoom, slice_depth));
    float low_freq_fbm = 0.625 * s.g + 0.25 * s.b + 0.125 * s.a;
    float combined = saturate(remap(s.r, -(1.0 - low_freq_fbm), 1.0, 0.0, 1.0));
    float value = panel == 0 ? s.r : panel == 1 ? s.g : panel == 2 ? s.b : combined;
    vec3 tint = panel == 0 ? vec3(1.0, 0.35, 0.3) : panel == 1 ? vec3(0.35, 1.0, 0.4)
              : panel == 2 ? vec3(0.35, 0.5, 1.0) : vec3(1.0);
    bool gap = mod(gl_FragCoord.x, panel_width) < 2.0 && panel > 0;
    fragColor = vec4(gap ? vec3(0.0) : value * tint, 1.0);
}
