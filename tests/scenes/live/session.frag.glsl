// Half of the previous frame plus half of the inputs: iMouse.xy / iResolution.xy, key A (code 65) held
// and the time, and `gain`.
void main() {
    vec4 previous = texelFetch(history, ivec2(gl_FragCoord.xy), 0);
    float key_a = texelFetch(keyboard, ivec2(65, 0), 0).r;
    vec4 inputs = vec4(iMouse.xy / iResolution.xy, 0.5 * key_a + 0.5 * fract(iTime), gain);
    fragColor = 0.5 * previous + 0.5 * inputs;
}
