// Shadertoy-style: colour from the pixel position and time (test_render predicts it with numpy).
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = fragCoord / iResolution.xy;
    fragColor = vec4(uv.x, uv.y, fract(iTime * 0.25), 1.0);
}
