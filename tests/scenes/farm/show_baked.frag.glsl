// Farm test: the three bakes side by side, blue moving with time.
void main() {
    vec4 t = texture(table, vUV);
    vec4 v = texture(volume, vec3(vUV, 0.6));
    float c = texelFetch(clock, ivec2(0), 0).r;
    fragColor = vec4(t.x, v.z, fract(iTime * 0.5) * 0.5 + c * 0.5, 1.0);
}
