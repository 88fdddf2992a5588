// The frame number, after work enough that the write takes a while on a CPU renderer.
void main() {
    float busy = 0.0;
    for (int i = 0; i < 64; i++) busy += sin(gl_FragCoord.x * 0.001 + float(i));
    fragColor = vec4(float(iFrame + 1) + 1e-9 * busy, 0.0, 0.0, 1.0);
}
