// Temporal scene, step 2: the full-resolution history (ping-pong). The pixel of each 4x4 block
// marched this frame (sparse.frag.glsl) is taken as it is; every other pixel is last frame's history
// reprojected along the wind: cloud matter at q now was at q + wind * dt a frame ago (the density is
// a function of p + wind * t), so the history is read where that point was on screen, at the cloud
// distance stored in the history's alpha. Pixels with no history yet (the first 16 frames) or
// reprojected off screen take the nearest fresh sample of their block.
// rgb = linear radiance, a = cloud distance (km); a = 0 means never marched.
#include "lib/common.glsl"
#include "temporal.glsl"

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    ivec2 block = min(pixel / 4, textureSize(sparse, 0) - 1);
    vec4 fresh = texelFetch(sparse, block, 0);
    if (pixel - block * 4 == bayerOffset(iFrame)) { fragColor = fresh; return; }
    vec4 previous = texelFetch(history, pixel, 0);
    if (previous.a <= 0.0) { fragColor = fresh; return; }
    vec3 ro = uCameraPos;
    vec3 rd = rayDirAtPixel(gl_FragCoord.xy, iResolution.xy);
    vec3 wind_step = vec3(wind.x, 0.0, wind.y) * iTimeDelta;
    // Two fixed-point steps: the distance at the reprojected spot is closer to this pixel's own.
    float distance_km = previous.a;
    vec2 uv = projectToUv(ro + rd * distance_km + wind_step);
    for (int i = 0; i < 2; ++i) {
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) break;
        distance_km = max(texture(history, uv).a, 1e-3);
        uv = projectToUv(ro + rd * distance_km + wind_step);
    }
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0)))) { fragColor = fresh; return; }
    vec4 reprojected = texture(history, uv);
    fragColor = reprojected.a > 0.0 ? reprojected : fresh;
}
