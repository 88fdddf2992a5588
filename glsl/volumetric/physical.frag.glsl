// Physically based single scattering through a box of participating medium (paper sec. 3.1).
// Writes linear radiance: rgb = in-scattered radiance + T * background, a = view transmittance T.
// DENSITY_GRID: sigma_t * density texture over the box [-1, 1]^3 (texel centres at (i + 0.5) / n),
// black background. Otherwise: constant sigma_t in the box [-box_half_size, box_half_size].
// Multiple scattering: ms_octaves > 1 adds the octaves (lib/multiple_scattering.glsl); with the
// density grid, ms_model = 1 instead takes the similarity-reduced sun and the baked fluence grid,
// ms_model = 2 the baked light field (ms_scatter / ms_combine .comp.glsl).
#include "lib/common.glsl"
#include "lib/camera.glsl"
#include "lib/phase.glsl"
#include "lib/volume.glsl"
#include "lib/multiple_scattering.glsl"

#ifdef DENSITY_GRID
// ms_model 1 replaces the octaves by the multiple-scattering grid (ms_fluence.comp.glsl).
#define MS_OCTAVES_ON (ms_octaves > 1 && ms_model == 0)
const vec3 BOX_MIN = vec3(-1.0);
const vec3 BOX_MAX = vec3(1.0);
float extinctionAt(vec3 p) { return sigma_t * max(texture(density, (p - BOX_MIN) / (BOX_MAX - BOX_MIN)).r, 0.0); }
vec3 backgroundRadiance() { return vec3(0.0); }
#else
#define MS_OCTAVES_ON (ms_octaves > 1)
#define BOX_MIN (-box_half_size)
#define BOX_MAX (box_half_size)
float extinctionAt(vec3 p) { return sigma_t; }
vec3 backgroundRadiance() { return background; }
#endif

// Optical depth from p to the box boundary toward the sun, light_steps midpoint samples (eq. 14).
float sunOpticalDepth(vec3 p, vec3 sun) {
    if (!sun_shadow) return 0.0;
    float dt = distanceToBoxExit(p, sun, BOX_MIN, BOX_MAX) / float(light_steps);
    float optical_depth = 0.0;
    for (int i = 0; i < light_steps; ++i) optical_depth += extinctionAt(p + sun * ((float(i) + 0.5) * dt)) * dt;
    return optical_depth;
}

#ifdef DENSITY_GRID
// A light field texel (fluence r, flux gba) as an HG lobe of mean cosine |flux| / fluence about the flux,
// scattered toward -rd by HG(g): HG(cos_flux, g * mean_cos) (two HG lobes convolve to HG(g1 g2)).
float fieldLobe(vec4 field, vec3 rd) {
    float flux = length(field.gba);
    float mean_cos = field.r > 0.0 ? min(flux / field.r, 0.95) : 0.0;
    float cos_field = flux > 0.0 ? -dot(rd, field.gba / flux) : 0.0;
    return field.r * phaseHG(cos_field, g * mean_cos);
}
#endif

void main() {
    vec3 ro = cameraRayOrigin();
    vec3 rd = cameraRayDir(gl_FragCoord.xy);
    vec3 sun = normalize(sun_dir);
    float phase = phaseHG(dot(rd, sun), g);
    vec3 radiance = vec3(0.0);
    float transmittance = 1.0;
    // ms_octaves > 1: octaves 1.. of the multiple-scattering approximation (lib/multiple_scattering.glsl).
    OctaveTransmittance octaves = startOctaves();
    float t_enter, t_exit;
    if (intersectBox(ro, rd, BOX_MIN, BOX_MAX, t_enter, t_exit)) {
        float dt = (t_exit - t_enter) / float(view_steps);
        for (int i = 0; i < view_steps; ++i) {
            vec3 p = ro + rd * (t_enter + (float(i) + 0.5) * dt);
            float extinction = extinctionAt(p);
            if (extinction <= 0.0) continue;
            float light_depth = sunOpticalDepth(p, sun);
            vec3 source = vec3(sun_irradiance * phase * (sun_shadow ? beer(light_depth) : 1.0));
#ifdef DENSITY_GRID
            if (ms_model == 1) {
                // Similarity: the sun attenuated by the reduced extinction (forward-scattered light
                // included), plus the isotropic multiply scattered fluence of ms_fluence.comp.glsl.
                float reduced_sun = sun_shadow ? beer((1.0 - albedo * g) * light_depth) : 1.0;
                float fluence = texture(ms_fluence, (p - BOX_MIN) / (BOX_MAX - BOX_MIN)).r;
                source = vec3(sun_irradiance * (phase * reduced_sun + phaseIsotropic() * fluence));
            } else if (ms_model == 2) {
                // Exact single scattering; the sun's forward-scattered light (the reduced sun beyond the
                // unscattered one) in a lobe of asymmetry ms_beam_g * g about the sun; the baked light
                // field as two lobes, order 1 (ms_order1: narrow, along the sun's light) and orders 2..
                // (ms_field, broad; ms_combine.comp.glsl): one lobe about their sum fits neither.
                float sun_t = sun_shadow ? beer(light_depth) : 1.0;
                float peak = max(g, 0.0) * max(g, 0.0);  // delta-Eddington's f, as msPeak() in ms_grid.glsl
                float reduced_sun = sun_shadow ? beer((1.0 - albedo * peak) * light_depth) : 1.0;
                vec3 uvw = (p - BOX_MIN) / (BOX_MAX - BOX_MIN);
                source = vec3(sun_irradiance * (phase * sun_t
                    + max(reduced_sun - sun_t, 0.0) * phaseHG(dot(rd, sun), g * ms_beam_g)
                    + fieldLobe(texture(ms_order1, uvw), rd) + fieldLobe(texture(ms_field, uvw), rd)));
            }
#endif
            integrateStep(integrator, radiance, transmittance, source, extinction, albedo, dt);
            if (MS_OCTAVES_ON) {
                integrateOctaves(octaves, ms_octaves, light_depth, dot(rd, sun), g, g, 0.0, extinction, albedo, dt,
                                 ms_attenuation, ms_contribution, ms_eccentricity);
            }
            if (transmittance < 1e-5 && (!MS_OCTAVES_ON || octaveMinTransmittanceKept(octaves, ms_octaves) < 1e-5)) break;
        }
    }
    if (MS_OCTAVES_ON) radiance += octaveRadiance(octaves, ms_octaves, vec3(sun_irradiance), transmittance, ms_thickness);
    fragColor = vec4(radiance + transmittance * backgroundRadiance(), transmittance);
}
