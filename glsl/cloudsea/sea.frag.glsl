// Cloud-sea fragment stage (paper sec. 1.4-1.5): relief parallax mapping of the height map, height-based
// colour gradient, soft sun lighting with self-shadowing, and haze toward the horizon.
// SEA_SIZE: world size of the plane (one uv unit), a pass define so world depths convert to uv.
#include "lib/common.glsl"
#include "lib/relief.glsl"
#include "sky.glsl"

#ifndef SEA_SIZE
#define SEA_SIZE 40.0
#endif
// SEA_SEGMENTS: grid cells per side of the generator's plane, for the wireframe view (Fig. 1).
#ifndef SEA_SEGMENTS
#define SEA_SEGMENTS 224.0
#endif

in vec3 vWorldPos;
in vec2 vUV;

// 1 on the edges of the generator's triangles (cell edges and the b-c diagonal of each cell), else 0;
// about one pixel wide, faded out where the cells get too small to tell apart.
float grid_wire(vec2 uv) {
    vec2 cell = uv * SEA_SEGMENTS;
    vec2 f = fract(cell);
    vec2 width = fwidth(cell);
    float edge_u = min(f.x, 1.0 - f.x) / max(width.x, 1e-6);
    float edge_v = min(f.y, 1.0 - f.y) / max(width.y, 1e-6);
    float diagonal = abs(f.x + f.y - 1.0) / max(width.x + width.y, 1e-6);
    // Where cells shrink below a few pixels the lines would merge into a flat tint: fade them out.
    float legible = 1.0 - smoothstep(0.15, 0.4, max(width.x, width.y));
    return legible * (1.0 - smoothstep(0.5, 1.0, min(min(edge_u, edge_v), diagonal)));
}

// Normal of the height field at uv, with `relief` world units of height per unit of h.
vec3 sea_normal(vec2 uv, float relief) {
    vec2 texel = 1.0 / vec2(textureSize(height, 0));
    float du = textureLod(height, uv + vec2(texel.x, 0.0), 0.0).r - textureLod(height, uv - vec2(texel.x, 0.0), 0.0).r;
    float dv = textureLod(height, uv + vec2(0.0, texel.y), 0.0).r - textureLod(height, uv - vec2(0.0, texel.y), 0.0).r;
    vec2 slope = vec2(du / (2.0 * texel.x), dv / (2.0 * texel.y)) * relief / SEA_SIZE;
    return normalize(vec3(-slope.x, 1.0, -slope.y));
}

void main() {
    vec3 to_eye = normalize(uCameraPos - vWorldPos);
    vec3 sun = normalize(sun_dir);
    // Tangent frame of the plane: u along +x, v along +z, normal +y.
    vec3 view_ts = vec3(to_eye.x, to_eye.z, to_eye.y);
    vec3 sun_ts = vec3(sun.x, sun.z, sun.y);
    // Seen from below (a live orbit under the sea) the relief is not defined.
    bool relief_on = rpm && view_ts.z > 0.0 && !(compare_split && gl_FragCoord.x < 0.5 * iResolution.x);

    vec2 uv = vUV;
    float shadow = 1.0;
    float relief_height = wave_height;
    if (relief_on) {
        float depth_uv = relief_depth / SEA_SIZE;
        float hit_depth;
        uv = relief_parallax_uv(height, vUV, view_ts, depth_uv, min_steps, max_steps, refine_steps, hit_depth);
        if (self_shadow) {
            shadow = relief_self_shadow(height, uv, hit_depth, sun_ts, depth_uv, shadow_steps, shadow_softness);
        }
        relief_height += relief_depth;
    }
    float h = textureLod(height, uv, 0.0).r;
    vec3 normal = sea_normal(uv, relief_height);

    // Crests catch the light, troughs keep the bluish shade of the layer below.
    vec3 albedo = mix(cloud_low_color, cloud_high_color, smoothstep(0.15, 0.85, h));
    float wrapped = saturate((dot(normal, sun) + 0.25) / 1.25);
    vec3 sky_light = mix(horizon_color, zenith_color, 0.5) * (0.3 + 0.25 * normal.y);
    // Thin crest edges glow when looking toward the sun (forward scattering through the cloud).
    float forward = pow(saturate(dot(-to_eye, sun)), 6.0) * (1.0 - normal.y) * 4.0;
    vec3 color = albedo * (sun_color * wrapped * shadow + sky_light) + sun_color * forward * shadow * 0.5;

    float distance_to_eye = length(vWorldPos - uCameraPos);
    float haze = 1.0 - exp(-distance_to_eye * fog_density);
    color = mix(color, sky_radiance(-to_eye, sun, zenith_color, horizon_color), haze);
    vec3 shown = sky_tonemap(color, exposure);
    if (view_mode == 1) shown = vec3(h);
    if (view_mode == 2) shown = mix(shown, vec3(0.1, 0.15, 0.3), 0.7 * grid_wire(vUV));
    fragColor = vec4(shown, 1.0);
}
