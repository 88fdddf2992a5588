// The newest value in red; green and blue shift the previous frame's red and green along.
// -D SLOW: a long loop that changes nothing (a few milliseconds a frame), so a worker can be killed mid-task.
void main() {
    vec4 prev = texelFetch(hist, ivec2(gl_FragCoord.xy), 0);
    float now = fract(float(iFrame) * 0.137 + gl_FragCoord.x / 64.0);
#ifdef SLOW
    float waste = 0.0;
    for (int i = 0; i < 4000; i++) {
        waste += sin(float(i) * 0.001 + gl_FragCoord.y);
    }
    now += waste * 1e-30;
#endif
    fragColor = vec4(now, prev.r, prev.g, 1.0);
}
