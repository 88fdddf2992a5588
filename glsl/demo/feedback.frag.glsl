// Adds `increment` to every channel of the previous frame: a ping-pong accumulation demo.
void main() {
    vec4 previous = texelFetch(accum, ivec2(gl_FragCoord.xy), 0);
    fragColor = previous + vec4(increment);
}
