// Samples a cube channel along the directions of an equirectangular panorama.
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = fragCoord / iResolution.xy;
    float lon = (uv.x * 2.0 - 1.0) * 3.14159265, lat = (uv.y - 0.5) * 3.14159265;
    vec3 dir = vec3(cos(lat) * sin(lon), sin(lat), cos(lat) * cos(lon));
    fragColor = texture(iChannel0, dir);
}
