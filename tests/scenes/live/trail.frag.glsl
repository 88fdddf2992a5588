// The previous frame of `trail`, times `fade`.
void main() { fragColor = texelFetch(trail, ivec2(gl_FragCoord.xy), 0) * fade; }
