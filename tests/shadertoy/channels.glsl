// Shadertoy channel 2 and glslViewer's u_tex0 on a single file; their resolutions in blue/alpha.
uniform vec2 u_tex0Resolution;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    ivec2 p = ivec2(fragCoord);
    if (p.y < 4) {
        fragColor = texelFetch(iChannel2, p, 0);
    } else {
        fragColor = texelFetch(u_tex0, p - ivec2(0, 4), 0);
    }
    if (p.x == 4) fragColor = vec4(iChannelResolution[2].xy / 255.0, u_tex0Resolution / 255.0);
}
