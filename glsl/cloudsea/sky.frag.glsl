// Background sky: gradient from horizon haze to zenith blue, sun glow and disk.
#include "lib/camera.glsl"
#include "sky.glsl"

void main() {
    vec3 dir = cameraRayDir(gl_FragCoord.xy);
    vec3 sun = normalize(sun_dir);
    vec3 color = sky_radiance(dir, sun, zenith_color, horizon_color) + sun_disk(dir, sun, radians(sun_size));
    fragColor = vec4(sky_tonemap(color, exposure), 1.0);
}
