// Phantom history, exponential variant: ema = mix(current, previous ema, ema_decay); the
// first frame starts from the current frame so the average never fades in from black.
void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 now = texelFetch(current, texel, 0);
    vec4 previous = texelFetch(ema, texel, 0);
    fragColor = iFrame == 0 ? now : mix(now, previous, ema_decay);
}
