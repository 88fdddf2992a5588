// Phantom history, exponential variant: ema = mix(current, previous ema, ema_decay). Alpha 1
// marks a written average; the first frame, or a fresh target after a resize (alpha 0),
// starts from the current frame so the average never fades in from black.
void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 now = vec4(texelFetch(current, texel, 0).rgb, 1.0);
    vec4 previous = texelFetch(ema, texel, 0);
    fragColor = (iFrame == 0 || previous.a < 0.5) ? now : mix(now, previous, ema_decay);
}
