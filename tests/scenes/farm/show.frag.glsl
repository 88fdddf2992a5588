void main() {
    fragColor = texelFetch(hist, ivec2(gl_FragCoord.xy), 0);
}
