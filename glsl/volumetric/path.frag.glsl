// Reference path tracer for the density grid (scene density_grid_path): same medium, sun and camera
// as physical.frag.glsl (DENSITY_GRID), with every order of scattering up to max_bounces; the grid
// may fill another box than [-1, 1]^3 (box_size: a crop of the cloud layer, tools/cloud_crop.py).
// Progressive: each frame adds samples_per_frame paths per pixel to the running mean in the
// ping-pong target `radiance` (rgb = mean radiance, a = samples so far), restarting at iFrame 0 and
// whenever a parameter or the camera changed since the last frame (path_settings.glsl).
// Seeded by (pixel, iFrame, seed): the same command gives the same pixels. Samples cut by the
// iteration budget (lib/path_volume.glsl) are left out of the mean; a = the samples that count.
#include "lib/common.glsl"
#include "lib/camera.glsl"
#include "lib/phase.glsl"
#include "lib/volume.glsl"

// The grid fills the box -box_size..box_size ([-1, 1]^3 by default).
#define PATH_BOX_MIN (-box_size)
#define PATH_BOX_MAX box_size
float pathExtinction(vec3 p) { return sigma_t * max(texture(density, (p - PATH_BOX_MIN) / (PATH_BOX_MAX - PATH_BOX_MIN)).r, 0.0); }
float pathMajorant(ivec3 cell) { return sigma_t * texelFetch(majorant, cell, 0).r; }
ivec3 pathMajorantCells() { return textureSize(majorant, 0); }
#include "lib/path_volume.glsl"
#include "path_settings.glsl"

// True when the target `settings` (last frame's) holds other settings than this frame's.
bool pathSettingsChanged() {
    for (int texel = 0; texel < PATH_SETTINGS_TEXELS; ++texel)
        if (texelFetch(settings, ivec2(texel, 0), 0) != pathSetting(texel)) return true;
    return false;
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    uint rng = hash_u32(uint(pixel.x) + 8192u * uint(pixel.y))
             ^ hash_u32(uint(iFrame) * 0x9E3779B9u + hash_u32(uint(seed) + 0x85EBCA6Bu));
    vec3 sun = normalize(sun_dir);
    float sum = 0.0, added = 0.0;
    for (int i = 0; i < samples_per_frame && --path_budget > 0; ++i) {
        // Box filter over the pixel (as Mitsuba's `box` reconstruction filter), or its centre.
        vec2 offset = pixel_jitter ? vec2(pathRandom(rng), pathRandom(rng)) : vec2(0.5);
        vec3 rd = cameraRayDir(vec2(pixel) + offset);
        float sample_radiance = pathRadiance(cameraRayOrigin(), rd, sun, sun_irradiance, albedo, g, max_bounces, rng);
        // A sample cut by the iteration budget is dropped, not counted as a dark path.
        if (pathBudgetExhausted()) break;
        sum += sample_radiance;
        added += 1.0;
    }
    bool restart = iFrame == 0 || pathSettingsChanged();
    vec4 previous = restart ? vec4(0.0) : texelFetch(radiance, pixel, 0);
    float count = previous.a;
    float mean = added > 0.0 ? mix(previous.r, sum / added, added / (count + added)) : previous.r;
    fragColor = vec4(vec3(mean), count + added);
}
