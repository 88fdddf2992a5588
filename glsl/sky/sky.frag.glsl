// Physically based sky (scene `sky`, Hillaire 2020): each pixel marches its view ray through the
// atmosphere (atmosphere.glsl) in sky_steps steps, with single scattering of the sun (Rayleigh and
// Mie phases, the sun's transmittance read from the baked `transmittance` table) plus Hillaire's
// multiple-scattering term sigma_s * Psi_ms from the baked `multiscattering` table, integrated per step
// as (S - S exp(-sigma_t dt)) / sigma_t; the sun's disc with limb darkening; a ground of albedo
// ground_albedo lit by the transmitted sun. Writes linear radiance; the sun's illuminance outside the
// atmosphere is sun_illuminance.
#include "atmosphere.glsl"
#include "lookup.glsl"
#include "../lib/camera.glsl"

// Direction toward the sun at local solar time time_of_day (hours) at latitude `latitude` with solar
// declination `declination` (degrees). World axes: x east, y up, -z north.
vec3 sunDirection() {
    float lat = radians(latitude), dec = radians(declination), hour = radians((time_of_day - 12.0) * 15.0);
    float east = -cos(dec) * sin(hour);
    float north = cos(lat) * sin(dec) - sin(lat) * cos(dec) * cos(hour);
    float up = sin(lat) * sin(dec) + cos(lat) * cos(dec) * cos(hour);
    return normalize(vec3(east, up, -north));
}

// Radiance of the sun's disc toward rd (0 off the disc): sun_illuminance spread over the disc of
// angular radius sun_radius degrees, with linear limb darkening I(m)/I(1) = 1 - u (1 - m), m the
// cosine of the angle out of the solar surface (u = 0.6 in visible light), normalised so the disc
// still delivers sun_illuminance.
vec3 sunDisc(vec3 rd, vec3 sun) {
    float radius = radians(sun_radius);
    float angle = acos(clamp(dot(rd, sun), -1.0, 1.0));
    if (angle >= radius) return vec3(0.0);
    float x = sin(angle) / sin(radius);
    float m = sqrt(max(0.0, 1.0 - x * x));
    const float u = 0.6;
    float solid_angle = 2.0 * ATMO_PI * (1.0 - cos(radius));
    return vec3(sun_illuminance / solid_angle * (1.0 - u * (1.0 - m)) / (1.0 - u / 3.0));
}

vec3 skyRadianceAlong(vec3 ro, vec3 rd, vec3 sun) {
    float r = length(ro), mu = dot(ro, rd) / r;
    bool ground = hitsGround(r, mu);
    float length_km = ground ? distanceToSphere(r, mu, BOTTOM_RADIUS) : distanceToSphere(r, mu, TOP_RADIUS);
    float cos_theta = dot(rd, sun);
    float phase_r = rayleighPhase(cos_theta), phase_m = miePhase(cos_theta);
    vec3 radiance = vec3(0.0), throughput = vec3(1.0);
    float dt = length_km / float(sky_steps);
    for (int i = 0; i < sky_steps; ++i) {
        vec3 p = ro + rd * ((float(i) + 0.5) * dt);
        float rp = length(p);
        float mu_sun = dot(p, sun) / rp;
        Medium m = mediumAt(rp - BOTTOM_RADIUS);
        vec3 single = (m.rayleigh * phase_r + vec3(m.mie * phase_m)) * transmittanceToSpace(rp, mu_sun);
        vec3 multiple = (m.rayleigh + vec3(m.mie)) * multipleScattering(rp, mu_sun);
        vec3 source = sun_illuminance * (single + multiple);
        vec3 step_t = exp(-m.extinction * dt);
        radiance += throughput * source * (1.0 - step_t) / max(m.extinction, vec3(1e-9));
        throughput *= step_t;
    }
    if (ground) {
        vec3 p = ro + rd * length_km;
        float mu_sun = dot(normalize(p), sun);
        radiance += throughput * ground_albedo / ATMO_PI * sun_illuminance * max(mu_sun, 0.0)
                  * transmittanceToSpace(BOTTOM_RADIUS, max(mu_sun, 0.0));
    } else {
        radiance += throughput * sunDisc(rd, sun);
    }
    return radiance;
}

void main() {
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    vec3 ro = vec3(0.0, BOTTOM_RADIUS + max(altitude, 0.001), 0.0);
    fragColor = vec4(skyRadianceAlong(ro, rd, sunDirection()), 1.0);
}
