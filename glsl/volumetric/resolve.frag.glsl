// Temporal scene, step 2: the full-resolution history (ping-pong). The pixel of each 4x4 block
// marched this frame (sparse.frag.glsl) is taken as it is (blending it with its history averages the
// jitter but blurs: 0.1-0.35 dB lower against the path-traced reference, tools/cloud_reference.py);
// every other pixel is last frame's history reprojected (bilinear; a Catmull-Rom read measured 0.1 dB
// lower):
// - by the cloud's own depth and motion: cloud matter at q now was at q + wind * dt a frame ago (the
//   density is a function of p + wind * t), at the distance stored in the history's alpha;
// - through the previous frame's camera (target `camera`, camera_history.frag.glsl), so a moving
//   camera is reprojected too;
// - clamped to the colour range of this frame's fresh samples around it (the 3x3 blocks about the
//   pixel: neighbourhood clamping, worked out per block by fresh_range.frag.glsl), so history that no longer matches what is there now (a moving
//   edge, a changed parameter, a disocclusion) is pulled to it instead of trailing as a 4x4 dither.
// Pixels with no history yet, or reprojected from off screen, take the fresh samples bilinearly.
// rgb = linear radiance, a = cloud distance (km); a = 0 means never marched.
#include "lib/common.glsl"
#include "temporal.glsl"
#include "sun_disc.glsl"

// All on by default; a define of 0 turns one off (tests/test_volumetric_perf.py shows what each does).
#ifndef TEMPORAL_CLAMP
#define TEMPORAL_CLAMP 1
#endif
// TEMPORAL_SUN_DISC 1 (the default): the clamp's upper end is raised by the sun disc's radiance on
// the disc, where the fresh samples about a pixel can all miss a disc narrower than their spacing
// (4 history pixels: at 320x180 the disc is 4 pixels across, at half resolution 2) and the clamp
// would erase it.
#ifndef TEMPORAL_SUN_DISC
#define TEMPORAL_SUN_DISC 1
#endif
#ifndef TEMPORAL_PREVIOUS_CAMERA
#define TEMPORAL_PREVIOUS_CAMERA 1
#endif


// The fresh samples interpolated at output pixel coordinate `pixel` (centres at +0.5): each sparse
// texel sits at the centre of its block's marched pixel, which moves every frame.
vec4 freshAt(vec2 pixel) {
    vec2 offset = vec2(bayerOffset(iFrame)) + 0.5;
    vec2 texel = (pixel - offset) / 4.0;
    ivec2 base = ivec2(floor(texel)), last = textureSize(sparse, 0) - 1;
    vec2 f = texel - vec2(base);
    vec4 a = texelFetch(sparse, clamp(base, ivec2(0), last), 0);
    vec4 b = texelFetch(sparse, clamp(base + ivec2(1, 0), ivec2(0), last), 0);
    vec4 c = texelFetch(sparse, clamp(base + ivec2(0, 1), ivec2(0), last), 0);
    vec4 d = texelFetch(sparse, clamp(base + ivec2(1, 1), ivec2(0), last), 0);
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

mat4 previousViewProjection() {
#if !TEMPORAL_PREVIOUS_CAMERA
    if (iFrame > 0) return uProjection * uView;
#endif
    return mat4(texelFetch(camera, ivec2(0, 0), 0), texelFetch(camera, ivec2(1, 0), 0),
                texelFetch(camera, ivec2(2, 0), 0), texelFetch(camera, ivec2(3, 0), 0));
}

bool offScreen(vec2 uv) { return any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))); }

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    ivec2 block = min(pixel / 4, textureSize(sparse, 0) - 1);
    bool marched = pixel - block * 4 == bayerOffset(iFrame);
    vec4 fresh = marched ? texelFetch(sparse, block, 0) : freshAt(gl_FragCoord.xy);
    // The colour range of this frame's samples in the 3x3 blocks around this one (fresh_range.frag.glsl).
    vec3 low = texelFetch(fresh_low, block, 0).rgb, high = texelFetch(fresh_high, block, 0).rgb;
    mat4 previous_camera = previousViewProjection();
    if (iFrame == 0 || previous_camera[3].w == 0.0) { fragColor = fresh; return; }
    vec3 ro = uCameraPos;
    vec3 rd = rayDirAtPixel(gl_FragCoord.xy, iResolution.xy);
    vec3 wind_step = vec3(wind.x, 0.0, wind.y) * iTimeDelta;
    // Where this pixel's cloud was on the previous frame's screen, at the distance of this frame's
    // fresh samples about it. (Two fixed-point steps that read the distance from the history there
    // instead, as before, measured 0.5 dB lower at frame 47 of the wind-blown clouds against the
    // 512-step march, and the same while panning, for two more history reads.)
    float distance_km = fresh.a > 0.0 ? fresh.a : max_distance;
    vec2 uv = projectToUvWith(previous_camera, ro + rd * distance_km + wind_step);
    if (offScreen(uv)) { fragColor = fresh; return; }
    vec4 reprojected = textureLod(history, uv, 0.0);
    if (reprojected.a <= 0.0) { fragColor = fresh; return; }
#if TEMPORAL_CLAMP
#if TEMPORAL_SUN_DISC
    high += sun_color * sun_intensity * analyticSunDisc(rd, normalize(sun_dir));
#endif
    vec3 kept = clamp(reprojected.rgb, low, high);
#else
    vec3 kept = reprojected.rgb;
#endif
    fragColor = marched ? fresh : vec4(kept, reprojected.a);
}
