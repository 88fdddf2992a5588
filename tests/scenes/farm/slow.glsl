// Farm test: a few milliseconds a frame on llvmpipe (a long loop per pixel), so a worker can be killed mid-task.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = fragCoord / iResolution.xy;
    float acc = 0.0;
    for (int i = 0; i < 400; i++) {
        acc += sin(uv.x * float(i) * 0.01 + iTime) * 0.0025;
    }
    fragColor = vec4(uv.x, fract(acc), fract(iTime * 0.25), 1.0);
}
