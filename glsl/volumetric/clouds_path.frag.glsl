// Path-traced reference of volumetric_clouds' own density field (scene volumetric_clouds_path): the
// same density (march.glsl, cloudDensity with detail), extinction, albedo, dual-lobe HG phase, sun
// and sky, with every order of scattering and none of the march's shortcuts (no ambient term, no
// powder, no darkness threshold, no light-distance cut, no multiple-scattering model): delta tracking
// through a baked majorant grid, ratio-tracked sun at each collision, the dual-lobe phase sampled
// exactly, paths escaping the clouds see the sky without the sun disc (the sun is reached by
// next-event estimation), Russian roulette. The haze of the march is applied per path at its first
// collision. Progressive: rgb = running mean of the radiance, a = samples; restarts at iFrame 0.
// The clouds stay at time cloud_time, whatever the frame's time.
#define CLOUD_TIME cloud_time
#include "march.glsl"
#include "clouds_path_box.glsl"

float pathExtinction(vec3 p) {
    if (distance(p, uCameraPos) > max_distance) return 0.0;
    return extinction * cloudDensity(p, true);
}
float pathMajorant(ivec3 cell) { return extinction * texelFetch(majorant, cell, 0).r; }
ivec3 pathMajorantCells() { return textureSize(majorant, 0); }
#include "lib/path_volume.glsl"

// A direction from the dual-lobe phase around d: the backward lobe with probability back_scatter.
vec3 sampleDualHG(vec3 d, inout uint rng) {
    return sampleHG(d, pathRandom(rng) < back_scatter ? g_back : g_forward, rng);
}

vec3 cloudPathRadiance(vec3 ro, vec3 rd, inout uint rng) {
    vec3 sun = normalize(sun_dir), sun_light = sun_color * sun_intensity;
    float t_enter, t_exit;
    if (!intersectBox(ro, rd, PATH_BOX_MIN, PATH_BOX_MAX, t_enter, t_exit)) return skyRadiance(rd, sun);
    vec3 p = ro + rd * t_enter, d = rd;
    vec3 throughput = vec3(1.0), radiance = vec3(0.0);
    float first_hit = -1.0;
    for (int bounce = 1; --path_budget > 0; ++bounce) {
        float t = deltaTrack(p, d, rng);
        if (t < 0.0) {
            radiance += throughput * (bounce == 1 ? skyRadiance(d, sun) : skyRadianceNoDisc(d, sun));
            break;
        }
        p += d * t;
        if (bounce == 1) first_hit = t_enter + t;
        throughput *= albedo;
        radiance += throughput * sun_light * phaseDualHG(dot(d, sun), g_forward, g_back, back_scatter)
                  * ratioTrackTransmittance(p, sun, rng);
        float weight = max(throughput.r, max(throughput.g, throughput.b));
        if (weight < 0.5) {
            if (pathRandom(rng) >= 2.0 * weight) break;
            throughput *= 0.5 / weight;
        }
        d = sampleDualHG(d, rng);
    }
    if (first_hit < 0.0) return radiance;
    return mix(radiance, sky_horizon, 1.0 - exp(-first_hit / haze_distance));
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    uint rng = hash_u32(uint(pixel.x) + 8192u * uint(pixel.y)) ^ hash_u32(uint(iFrame) * 0x9E3779B9u + hash_u32(uint(path_seed) + 0x85EBCA6Bu));
    vec3 rd = cameraRayDir(vec2(pixel) + vec2(pathRandom(rng), pathRandom(rng)));
    vec3 sample_radiance = cloudPathRadiance(cameraRayOrigin(), rd, rng);
    vec4 previous = iFrame == 0 ? vec4(0.0) : texelFetch(radiance, pixel, 0);
    // A sample cut by the iteration budget is dropped, not counted as a dark path.
    if (pathBudgetExhausted()) { fragColor = previous; return; }
    fragColor = vec4(mix(previous.rgb, sample_radiance, 1.0 / (previous.a + 1.0)), previous.a + 1.0);
}
