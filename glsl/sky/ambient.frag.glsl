// The sky's mean radiance over the upper hemisphere seen from height `ambient_height` km (1x1
// target `sky_ambient`): 64 cosine-spaced directions, each a 16-step march through the atmosphere
// (render.glsl). Uniform light L from every direction of a hemisphere, scattered by any
// normalised phase function, gives back L: the clouds' ambient source. Re-done every frame (cheap:
// one pixel), so it follows the sun.
#define SKY_SUN_ILLUMINANCE sun_intensity
#define SKY_SUN_RADIUS 0.2666
#define SKY_GROUND_ALBEDO vec3(0.08, 0.1, 0.06)
#include "atmosphere.glsl"
#include "lookup.glsl"
#include "render.glsl"

void main() {
    vec3 sun = normalize(sun_dir);
    vec3 ro = vec3(0.0, BOTTOM_RADIUS + 0.5 * (cloud_bottom + cloud_top), 0.0);
    vec3 sum = vec3(0.0);
    const int N = 8;
    for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i) {
            // Uniform in solid angle over the upper hemisphere: cos(zenith) uniform in (0, 1].
            float cos_z = 1.0 - (float(j) + 0.5) / float(N);
            float phi = 2.0 * ATMO_PI * (float(i) + 0.5) / float(N);
            float sin_z = sqrt(1.0 - cos_z * cos_z);
            vec3 d = vec3(sin_z * cos(phi), cos_z, sin_z * sin(phi));
            vec3 transmittance;
            sum += atmosphereSegment(ro, d, sun, 1e9, 16, transmittance);
        }
    fragColor = vec4(sum / float(N * N), 1.0);
}
