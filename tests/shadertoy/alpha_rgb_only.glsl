// Writes only .rgb, as many Shadertoy shaders do; Shadertoy shows it opaque.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    fragColor.rgb = vec3(0.25, 0.5, 0.75);
}
