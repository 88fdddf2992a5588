// glslViewer multi-buffer file: BUFFER_0 writes a ramp, DOUBLE_BUFFER_0 counts frames, main shows both.
#ifdef GL_ES
precision highp float;
#endif
uniform sampler2D u_buffer0;
uniform sampler2D u_doubleBuffer0;
uniform vec2 u_resolution;
uniform int u_frame;
varying vec2 v_texcoord;

void main() {
#if defined(BUFFER_0)
    gl_FragColor = vec4(v_texcoord.x, 0.0, 0.0, 1.0);
#elif defined(DOUBLE_BUFFER_0)
    gl_FragColor = texture2D(u_doubleBuffer0, v_texcoord) + vec4(0.0, 0.125, 0.0, 0.0);
#else
    vec4 a = texture2D(u_buffer0, v_texcoord);
    vec4 b = texture2D(u_doubleBuffer0, v_texcoord);
    gl_FragColor = vec4(a.r, b.g, v_texcoord.y, 0.0);
#endif
}
