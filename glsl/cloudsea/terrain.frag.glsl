// Terrain fragment stage (Fig. 5): layers painted by height and slope (grass, rock, snow), sun and sky
// light, cloud mist where the slopes dip into the sea, haze with distance.
// TERRAIN_SIZE: world size of the terrain plane (one uv unit), a pass define.
#include "lib/common.glsl"
#include "lib/gradient_noise.glsl"
#include "sky.glsl"

#ifndef TERRAIN_SIZE
#define TERRAIN_SIZE 80.0
#endif

in vec3 vWorldPos;
in vec2 vUV;

// World-space unit normal of the terrain at uv (central differences of the baked height map).
vec3 terrain_normal(vec2 uv) {
    vec2 texel = 1.0 / vec2(textureSize(terrain, 0));
    float du = texture(terrain, uv + vec2(texel.x, 0.0)).r - texture(terrain, uv - vec2(texel.x, 0.0)).r;
    float dv = texture(terrain, uv + vec2(0.0, texel.y)).r - texture(terrain, uv - vec2(0.0, texel.y)).r;
    vec2 slope = vec2(du / (2.0 * texel.x), dv / (2.0 * texel.y)) * terrain_height / TERRAIN_SIZE;
    return normalize(vec3(-slope.x, 1.0, -slope.y));
}

void main() {
    vec3 sun = normalize(sun_dir);
    vec3 normal = terrain_normal(vUV);
    float steepness = 1.0 - normal.y;
    // Broken layer boundaries: brush strokes rather than contour lines.
    float jitter = unity_gradientNoise(vWorldPos.xz * 0.35) + 0.5 * unity_gradientNoise(vWorldPos.xz * 1.7);
    float detail = unity_gradientNoise(vWorldPos.xz * 6.0) * 0.5 + 0.5;

    vec3 grass = mix(vec3(0.10, 0.20, 0.05), vec3(0.22, 0.30, 0.10), detail);
    vec3 rock = mix(vec3(0.22, 0.17, 0.13), vec3(0.42, 0.35, 0.28), detail);
    vec3 snow = vec3(0.92, 0.94, 0.98);
    float height_above = vWorldPos.y + jitter * 1.5;
    float grass_amount = smoothstep(grass_line + 1.0, grass_line - 1.0, height_above) * smoothstep(0.45, 0.25, steepness);
    vec3 albedo = mix(rock, grass, grass_amount);
    float snow_amount = smoothstep(snow_line - 0.8, snow_line + 0.8, height_above) * smoothstep(0.6, 0.35, steepness + 0.1 * jitter);
    albedo = mix(albedo, snow, snow_amount);

    float direct = max(dot(normal, sun), 0.0);
    vec3 sky_light = mix(horizon_color, zenith_color, 0.5) * (0.35 + 0.25 * normal.y);
    vec3 color = albedo * (sun_color * direct + sky_light);

    // The cloud sea swallows the foot of the slopes.
    float mist = smoothstep(sea_level + 0.6 * wave_height, sea_level - 0.3 * wave_height, vWorldPos.y);
    color = mix(color, cloud_high_color * (sun_color * 0.7 + sky_light), mist * 0.85);

    vec3 to_eye = normalize(uCameraPos - vWorldPos);
    float haze = 1.0 - exp(-length(vWorldPos - uCameraPos) * fog_density);
    color = mix(color, sky_radiance(-to_eye, sun, zenith_color, horizon_color), haze);
    fragColor = vec4(sky_tonemap(color, exposure), 1.0);
}
