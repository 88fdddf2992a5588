// Temporal scene, step 1: marches one pixel of every 4x4 block of the output (bayerOffset(iFrame))
// into a quarter-resolution target, with the fast march (march_mode 1) or the paper's (0).
// rgb = linear radiance of that output pixel (clouds over the sky), a = opacity-weighted cloud
// distance, km (max_distance where there are no clouds), for the resolve pass's reprojection.
#include "march.glsl"
#include "temporal.glsl"

void main() {
    vec2 full_size = vec2(textureSize(history, 0));  // the output's size
    vec2 pixel = min(floor(gl_FragCoord.xy) * 4.0 + vec2(bayerOffset(iFrame)), full_size - 1.0);
    vec3 rd = rayDirAtPixel(pixel + 0.5, full_size);
    // The jitter pattern changes every 16 frames, so a pixel's successive marches differ.
    float jitter = rayJitter(pixel, iFrame / 16);
    float cloud_distance;
    vec4 clouds = marchCloudLayer(cameraRayOrigin(), rd, jitter, cloud_distance);
    fragColor = vec4(composeOverSky(clouds, rd), cloud_distance);
}
