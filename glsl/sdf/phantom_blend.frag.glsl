// Phantom output (paper eq. 5 as intended): the last N frames blended with weights
// w_i = 1/i (i = 1 newest .. N) divided by their sum, so a still scene is unchanged;
// or the exponential moving average; or the current frame alone.
#include "phantom_stamp.glsl"
const int HISTORY_OFF = 0;
const int HISTORY_HARMONIC = 1;
const int HISTORY_EXPONENTIAL = 2;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    if (history_mode == HISTORY_EXPONENTIAL) {
        fragColor = vec4(texelFetch(ema, texel, 0).rgb, 1.0);
        return;
    }
    if (history_mode == HISTORY_OFF) {
        fragColor = vec4(texelFetch(current, texel, 0).rgb, 1.0);
        return;
    }
    ivec2 tileSize = textureSize(current, 0);
    // Only tiles stamped with the frame they should hold take part, with the weights
    // renormalised over them: before N frames exist, and after N changes or a resize.
    int count = min(iFrame + 1, history_length);
    vec3 weighted = vec3(0.0);
    float weightSum = 0.0;
    for (int i = 1; i <= count; i++) {
        int frame = iFrame - (i - 1);
        int slot = frame % history_length;
        ivec2 tile = ivec2(slot % HISTORY_TILES_X, slot / HISTORY_TILES_X);
        vec4 past = texelFetch(history, tile * tileSize + texel, 0);
        if (past.a != historyStamp(frame)) continue;
        float weight = 1.0 / float(i);
        weighted += weight * past.rgb;
        weightSum += weight;
    }
    // The newest tile was written this frame, so weightSum > 0 always; guard anyway.
    if (weightSum == 0.0) { fragColor = vec4(texelFetch(current, texel, 0).rgb, 1.0); return; }
    fragColor = vec4(weighted / weightSum, 1.0);
}
