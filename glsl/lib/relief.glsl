// Relief parallax mapping (Policarpo, Oliveira & Comba 2005): a linear search along the view ray in
// tangent space, then a binary refinement, and an optional self-shadow march toward the light.
// Conventions: the height map's red channel is h in [0, 1], 1 at the polygon surface; the relief
// lies below the polygon at depth (1 - h) * depth_uv, measured in uv units. Tangent space: x along +u,
// y along +v, z along the surface normal. No #version, no main.

// Relief depth in [0, 1] (0 = polygon surface, 1 = deepest) at uv.
float relief_depth_at(sampler2D height_map, vec2 uv) { return 1.0 - textureLod(height_map, uv, 0.0).r; }

// Linear-search layer count: max_steps at grazing view (view_ts.z = 0), min_steps looking straight down.
int relief_linear_steps(vec3 view_ts, int min_steps, int max_steps) {
    return max(1, int(mix(float(max_steps), float(min_steps), abs(view_ts.z)) + 0.5));
}

// view_ts: unit vector from the surface point toward the eye, tangent space (z > 0 faces the viewer).
// depth_uv: relief depth of h = 0 in uv units. Returns the uv where the view ray meets the relief;
// hit_depth receives the depth in [0, 1] of that point (uv = uv + parallax * hit_depth).
vec2 relief_parallax_uv(sampler2D height_map, vec2 uv, vec3 view_ts, float depth_uv,
                        int min_steps, int max_steps, int refine_steps, out float hit_depth) {
    // uv shift over the whole depth: the ray enters the surface opposite to the view direction.
    vec2 parallax = -view_ts.xy / max(view_ts.z, 1e-3) * depth_uv;
    int steps = relief_linear_steps(view_ts, min_steps, max_steps);
    float layer = 1.0 / float(steps);
    float above = 0.0;
    float below = 1.0;
    for (int i = 1; i <= steps; ++i) {
        float ray_depth = float(i) * layer;
        if (ray_depth >= relief_depth_at(height_map, uv + parallax * ray_depth)) {
            below = ray_depth;
            break;
        }
        above = ray_depth;
    }
    for (int i = 0; i < refine_steps; ++i) {
        float middle = 0.5 * (above + below);
        if (middle >= relief_depth_at(height_map, uv + parallax * middle)) below = middle;
        else above = middle;
    }
    hit_depth = 0.5 * (above + below);
    return uv + parallax * hit_depth;
}

// Soft self-shadowing: march from the hit point (uv, hit_depth) up toward the light.
// light_ts: unit vector toward the light in tangent space; softness: how fast an occluder darkens.
// Returns 1 for lit, toward 0 where relief above the ray blocks the light.
float relief_self_shadow(sampler2D height_map, vec2 uv, float hit_depth, vec3 light_ts, float depth_uv,
                         int steps, float softness) {
    if (light_ts.z <= 0.0) return 0.0;
    // The search leaves hit_depth up to half a refined layer below the relief; starting there would
    // let the point shadow itself, so start on the relief at uv.
    hit_depth = min(hit_depth, relief_depth_at(height_map, uv));
    if (hit_depth <= 0.0) return 1.0;
    vec2 toward_light = light_ts.xy / light_ts.z * depth_uv;
    float occlusion = 0.0;
    for (int i = 1; i <= steps; ++i) {
        float rise = hit_depth * float(i) / float(steps);
        float ray_depth = hit_depth - rise;
        float blocker = ray_depth - relief_depth_at(height_map, uv + toward_light * rise);
        // Occluders near the hit point cast darker shadows than distant ones (penumbra widens).
        occlusion = max(occlusion, blocker * (1.0 - float(i - 1) / float(steps)));
    }
    return 1.0 - clamp(occlusion * softness, 0.0, 1.0);
}
