// Defines its own main only when not under shaderlab's -D WRAPPED; otherwise mainImage.
void mainImage(out vec4 fragColor, in vec2 fragCoord) { fragColor = vec4(0.0, 1.0, 0.0, 1.0); }
#ifndef WRAPPED
out vec4 color;
void main() { mainImage(color, gl_FragCoord.xy); color.b = 1.0; }
#endif
