// Phantom output (paper eq. 5 as intended): the last N frames blended with weights
// w_i = 1/i (i = 1 newest .. N) divided by their sum, so a still scene is unchanged;
// or the exponential moving average; or the current frame alone.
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
    // Before N frames exist only the ones rendered so far take part (weights renormalised).
    int count = min(iFrame + 1, history_length);
    vec3 weighted = vec3(0.0);
    float weightSum = 0.0;
    for (int i = 1; i <= count; i++) {
        int slot = (iFrame - (i - 1)) % history_length;
        ivec2 tile = ivec2(slot % HISTORY_TILES_X, slot / HISTORY_TILES_X);
        float weight = 1.0 / float(i);
        weighted += weight * texelFetch(history, tile * tileSize + texel, 0).rgb;
        weightSum += weight;
    }
    fragColor = vec4(weighted / weightSum, 1.0);
}
