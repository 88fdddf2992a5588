// Shadertoy inputs beyond the basics: iSampleRate and iChannelTime.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    fragColor = vec4(iSampleRate / 100000.0, iChannelTime[0] / 10.0, iChannelTime[3] / 10.0, 1.0);
}
