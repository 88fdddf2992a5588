// Multiple-scattering look-up table (Hillaire 2020 sec. 5): for a point at radius r (y) and the sun
// at cos-zenith mu_sun (x), the second-order luminance L_2 and the transfer f_ms integrated over the
// sphere of directions (8x8 directions, 20 steps each, isotropic phase, ground albedo 0.3 lit by the
// sun), then Psi_ms = L_2 / (1 - f_ms) (eq. 9-10): every higher order as a geometric series.
// Baked once (the table does not depend on the sun's azimuth, and the sun's elevation is its x).
#include "atmosphere.glsl"
#define SKY_BAKING_MULTISCATTERING
#include "lookup.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

const float GROUND_ALBEDO = 0.3;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(texel, uImageSize.xy))) return;
    vec2 uv = (vec2(texel) + 0.5) / vec2(uImageSize.xy);
    float mu_sun = uv.x * 2.0 - 1.0;
    float r = BOTTOM_RADIUS + uv.y * (TOP_RADIUS - BOTTOM_RADIUS);
    r = clamp(r, BOTTOM_RADIUS + 0.01, TOP_RADIUS - 0.01);
    vec3 sun = vec3(sqrt(max(0.0, 1.0 - mu_sun * mu_sun)), mu_sun, 0.0);
    vec3 origin = vec3(0.0, r, 0.0);
    vec3 luminance = vec3(0.0), transfer = vec3(0.0);
    const int N = 8;
    const float isotropic = 1.0 / (4.0 * ATMO_PI);
    for (int j = 0; j < N; ++j)
        for (int i = 0; i < N; ++i) {
            // Uniform directions on the sphere (equal-area: cos theta uniform in [-1, 1]).
            float cos_theta = 1.0 - 2.0 * (float(j) + 0.5) / float(N);
            float phi = 2.0 * ATMO_PI * (float(i) + 0.5) / float(N);
            float sin_theta = sqrt(1.0 - cos_theta * cos_theta);
            vec3 d = vec3(sin_theta * cos(phi), cos_theta, sin_theta * sin(phi));
            float mu = d.y;
            bool ground = hitsGround(r, mu);
            float length_km = ground ? distanceToSphere(r, mu, BOTTOM_RADIUS) : distanceToSphere(r, mu, TOP_RADIUS);
            const int STEPS = 20;
            float dt = length_km / float(STEPS);
            vec3 throughput = vec3(1.0), l2 = vec3(0.0), f = vec3(0.0);
            for (int k = 0; k < STEPS; ++k) {
                vec3 p = origin + d * ((float(k) + 0.5) * dt);
                float rp = length(p);
                Medium m = mediumAt(rp - BOTTOM_RADIUS);
                vec3 scattering = m.rayleigh + vec3(m.mie);
                vec3 step_t = exp(-m.extinction * dt);
                vec3 integral = (1.0 - step_t) / max(m.extinction, vec3(1e-9));  // of T over the step
                vec3 sun_t = transmittanceToSpace(rp, dot(p, sun) / rp);
                l2 += throughput * scattering * sun_t * isotropic * integral;
                f += throughput * scattering * integral;
                throughput *= step_t;
            }
            if (ground) {
                vec3 p = origin + d * length_km;
                float mu_ground = max(dot(normalize(p), sun), 0.0);
                l2 += throughput * transmittanceToSpace(BOTTOM_RADIUS, mu_ground) * mu_ground * GROUND_ALBEDO / ATMO_PI;
            }
            // Averaged over the sphere (each direction carries 1/N^2 of 4 pi; f_ms uses the isotropic phase).
            luminance += l2 / float(N * N);
            transfer += f * isotropic * 4.0 * ATMO_PI / float(N * N);
        }
    imageStore(multiscattering, texel, vec4(luminance / max(1.0 - transfer, vec3(1e-3)), 1.0));
}
