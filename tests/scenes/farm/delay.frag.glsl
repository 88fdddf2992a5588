// The newest value in red; green and blue shift the previous frame's red and green along.
void main() {
    vec4 prev = texelFetch(hist, ivec2(gl_FragCoord.xy), 0);
    float now = fract(float(iFrame) * 0.137 + gl_FragCoord.x / 64.0);
    fragColor = vec4(now, prev.r, prev.g, 1.0);
}
