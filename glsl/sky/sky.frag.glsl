// Physically based sky (scene `sky`, Hillaire 2020): each pixel marches its view ray through the
// atmosphere (atmosphere.glsl, render.glsl) in sky_steps steps, with single scattering of the sun (Rayleigh and
// Mie phases, the sun's transmittance read from the baked `transmittance` table) plus Hillaire's
// multiple-scattering term sigma_s * Psi_ms from the baked `multiscattering` table, integrated per step
// as (S - S exp(-sigma_t dt)) / sigma_t; the sun's disc with limb darkening; a ground of albedo
// ground_albedo lit by the transmitted sun. Writes linear radiance; the sun's illuminance outside the
// atmosphere is sun_illuminance.
#include "atmosphere.glsl"
#include "lookup.glsl"
#include "render.glsl"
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

void main() {
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    vec3 ro = vec3(0.0, BOTTOM_RADIUS + max(altitude, 0.001), 0.0);
    fragColor = vec4(atmosphereRadiance(ro, rd, sunDirection(), sky_steps), 1.0);
}
