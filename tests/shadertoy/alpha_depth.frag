// glslViewer style, stores a "depth" in alpha.
uniform vec2 u_resolution;
void main() {
    gl_FragColor = vec4(gl_FragCoord.x / u_resolution.x, 0.5, 0.0, 0.2);
}
