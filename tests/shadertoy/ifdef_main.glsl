// A file shared with another tool: its own main lives behind #ifdef, with an include only that tool has.
#ifdef OTHER_TOOL
#include "other_tool_only.glsl"
uniform vec2 resolution;
void main() { gl_FragColor = vec4(1.0, 0.0, 0.0, 1.0); }
#elif defined(SHADERLAB) && __VERSION__ >= 300
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    fragColor = vec4(fragCoord.x / iResolution.x, 0.0, 1.0, 1.0);
}
#else
#error not reached
#endif
