// Path-traced reference of volumetric_clouds' own density field (scene volumetric_clouds_path): the
// same density (march.glsl, cloudDensity with detail), extinction, albedo, dual-lobe HG phase, sun
// and sky, with every order of scattering (up to max_bounces) and none of the march's shortcuts (no
// ambient term, no powder, no darkness threshold, no light-distance cut, no multiple-scattering
// model): delta tracking through a baked majorant grid, ratio-tracked sun at each collision, the
// dual-lobe phase sampled exactly, paths escaping the clouds see the sky without the sun disc (the
// sun is reached by next-event estimation), Russian roulette. The haze of the march is applied per
// path at its first collision. Progressive: rgb = running mean of the radiance, a = samples;
// restarts at iFrame 0. The clouds stay at time cloud_time, whatever the frame's time.
// With PHYSICAL_SKY and CURVED_EARTH (volumetric_clouds_sky_path) the same for the curved layer
// under the physical sky: the sun reaches each collision through the air above it (the sky's
// transmittance table), a path leaving the clouds sees the sky and the lit ground from where it last
// scattered (render.glsl, without the disc), and the air between the camera and the first
// collision scatters and dims as the march's aerial perspective does.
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

// The light a path that leaves the clouds toward d after scattering at p sees (no sun disc).
vec3 escapingLight(vec3 p, vec3 d, vec3 sun) {
#ifdef PHYSICAL_SKY
    return atmosphereRadiance(atmospherePoint(p), d, sun, 24, false);
#else
    return skyRadianceNoDisc(d, sun);
#endif
}

// The path's radiance as the camera sees it through the air in front of its first collision, at
// distance first_hit.
vec3 throughAir(vec3 radiance, vec3 ro, vec3 rd, vec3 sun, float first_hit) {
#ifdef PHYSICAL_SKY
    vec3 air_transmittance;
    vec3 air = atmosphereSegment(atmospherePoint(ro), rd, sun, first_hit, 12, air_transmittance);
    return radiance * air_transmittance + air;
#else
    return mix(radiance, sky_horizon, 1.0 - exp(-first_hit / haze_distance));
#endif
}

vec3 cloudPathRadiance(vec3 ro, vec3 rd, inout uint rng) {
    vec3 sun = normalize(sun_dir);
    float t_enter, t_exit;
    if (!intersectBox(ro, rd, PATH_BOX_MIN, PATH_BOX_MAX, t_enter, t_exit)) return skyRadiance(rd, sun);
    vec3 p = ro + rd * t_enter, d = rd;
    vec3 throughput = vec3(1.0), radiance = vec3(0.0);
    float first_hit = -1.0;
    for (int bounce = 1; --path_budget > 0; ++bounce) {
        float t = deltaTrack(p, d, rng);
        if (t < 0.0) {
            radiance += throughput * (bounce == 1 ? skyRadiance(d, sun) : escapingLight(p, d, sun));
            break;
        }
        p += d * t;
        if (bounce == 1) first_hit = t_enter + t;
        throughput *= albedo;
        radiance += throughput * sunAbove(p, sun) * phaseDualHG(dot(d, sun), g_forward, g_back, back_scatter)
                  * ratioTrackTransmittance(p, sun, rng);
        if (max_bounces > 0 && bounce >= max_bounces) break;
        float weight = max(throughput.r, max(throughput.g, throughput.b));
        if (weight < 0.5) {
            if (pathRandom(rng) >= 2.0 * weight) break;
            throughput *= 0.5 / weight;
        }
        d = sampleDualHG(d, rng);
    }
    if (first_hit < 0.0) return radiance;
    return throughAir(radiance, ro, rd, sun, first_hit);
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    uint rng = hash_u32(uint(pixel.x) + 8192u * uint(pixel.y)) ^ hash_u32(uint(iFrame) * 0x9E3779B9u + hash_u32(uint(path_seed) + 0x85EBCA6Bu));
    vec2 offset = vec2(pathRandom(rng), pathRandom(rng));
    vec3 rd = cameraRayDir(vec2(pixel) + (pixel_jitter ? offset : vec2(0.5)));
    vec3 sample_radiance = cloudPathRadiance(cameraRayOrigin(), rd, rng);
    vec4 previous = iFrame == 0 ? vec4(0.0) : texelFetch(radiance, pixel, 0);
    // A sample cut by the iteration budget is dropped, not counted as a dark path.
    if (pathBudgetExhausted()) { fragColor = previous; return; }
    fragColor = vec4(mix(previous.rgb, sample_radiance, 1.0 / (previous.a + 1.0)), previous.a + 1.0);
}
