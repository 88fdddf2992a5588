void main() { fragColor = vec4(texelFetch(baked, ivec2(gl_FragCoord.xy), 0).rgb, 1.0); }
