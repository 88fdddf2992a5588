// Multiple scattering for ray marchers by Wrenninge et al.'s octaves ("Oz: The Great and Volumetric",
// SIGGRAPH 2013 talk; Production Volume Rendering course notes 2017): octave i repeats single
// scattering with the extinction seen by the view AND light paths scaled by a^i (attenuation),
// the scattered light by b^i (contribution) and the phase eccentricity g by c^i (eccentricity);
// octave 0 is plain single scattering. b <= a keeps the sum bounded. No #version, no main.
// Needs lib/phase.glsl.

// Most octaves any scene may ask for (ms_octaves is clamped to it).
const int MS_MAX_OCTAVES = 8;

// Octaves 1 .. MS_MAX_OCTAVES-1 along one ray (index 0 unused: the caller's own single scattering):
// view transmittance t[i] and in-scattered radiance l[i] per unit of the light's radiance.
struct OctaveTransmittance { float t[MS_MAX_OCTAVES]; float l[MS_MAX_OCTAVES]; };

OctaveTransmittance startOctaves() {
    OctaveTransmittance o;
    for (int i = 0; i < MS_MAX_OCTAVES; ++i) { o.t[i] = 1.0; o.l[i] = 0.0; }
    return o;
}

// Smallest view transmittance of octaves 1 .. octaves-1 (the least attenuated is the last): a ray
// march may stop only when this one, too, is negligible.
float octaveMinTransmittanceKept(OctaveTransmittance o, int octaves) {
    return o.t[clamp(octaves, 1, MS_MAX_OCTAVES) - 1];
}

// What integrateOctaves works out that depends only on the ray and the uniforms (a march may compute
// it once per ray): octave i's phase (cos_theta is fixed along a ray), attenuation a^i
// and scale (b^i / a^i) * albedo.
struct OctaveTerms { float phase[MS_MAX_OCTAVES]; float a[MS_MAX_OCTAVES]; float scale[MS_MAX_OCTAVES]; };

OctaveTerms octaveTerms(int octaves, float cos_theta, float g_forward, float g_back, float back_weight, float albedo,
                        float a, float b, float c) {
    OctaveTerms k;
    float ai = 1.0, bi = 1.0, ci = 1.0;
    for (int i = 0; i < MS_MAX_OCTAVES; ++i) { k.phase[i] = 0.0; k.a[i] = 1.0; k.scale[i] = 0.0; }
    for (int i = 1; i < min(octaves, MS_MAX_OCTAVES); ++i) {
        ai *= a; bi *= b; ci *= c;
        k.phase[i] = phaseDualHG(cos_theta, ci * g_forward, ci * g_back, back_weight);
        k.a[i] = ai;
        k.scale[i] = (bi / max(ai, 1e-6)) * albedo;
    }
    return k;
}

// Octaves 1 .. octaves-1 of one view-march step (integrateOctaves) with its terms k (octaveTerms).
void integrateOctavesWith(inout OctaveTransmittance o, int octaves, OctaveTerms k, float light_optical_depth,
                          float sigma_t, float dt) {
    for (int i = 1; i < min(octaves, MS_MAX_OCTAVES); ++i) {
        float step_transmittance = exp(-k.a[i] * sigma_t * dt);
        o.l[i] += o.t[i] * k.phase[i] * exp(-k.a[i] * light_optical_depth) * k.scale[i] * (1.0 - step_transmittance);
        o.t[i] *= step_transmittance;
    }
}

// Adds octaves 1 .. octaves-1 of one view-march step of length dt (per unit light; octaveRadiance
// sums them at the end of the ray). light_optical_depth: tau toward the light from the sample; cos_theta: dot(view dir, toward light);
// the phase is the dual HG lobe (g_forward, g_back, back_weight); sigma_t, albedo at the sample;
// a, b, c: attenuation, contribution and eccentricity factors. Exact per-step integral of
// b^i sigma_s J_i exp(-a^i sigma_t s) ds, as integrateStepAnalytic. A march whose cos_theta is fixed
// along the ray can work out octaveTerms once and call integrateOctavesWith instead.
void integrateOctaves(inout OctaveTransmittance o, int octaves, float light_optical_depth, float cos_theta, float g_forward, float g_back,
                      float back_weight, float sigma_t, float albedo, float dt, float a, float b, float c) {
    OctaveTerms k = octaveTerms(octaves, cos_theta, g_forward, g_back, back_weight, albedo, a, b, c);
    integrateOctavesWith(o, octaves, k, light_optical_depth, sigma_t, dt);
}

// Radiance of octaves 1 .. octaves-1 at the end of a ray, for a light of radiance sun_radiance
// (irradiance times colour). thickness > 0 is this project's escape correction: octave i is
// weighted by P^i with P = 1 - exp(-tau_view / thickness), tau_view the optical depth of the whole
// view ray (of octave 0). P is a stand-in for the chance that light scattered in this column
// scatters again before it escapes: near 0 in thin wisps, where the octaves over-brighten, 1 in
// thick cloud. thickness = 0 turns it off (Wrenninge's octaves unchanged).
vec3 octaveRadiance(OctaveTransmittance o, int octaves, vec3 sun_radiance, float view_transmittance,
                    float thickness) {
    float keep = thickness > 0.0 ? 1.0 - pow(max(view_transmittance, 1e-30), 1.0 / thickness) : 1.0;
    float weight = 1.0, sum = 0.0;
    for (int i = 1; i < min(octaves, MS_MAX_OCTAVES); ++i) {
        weight *= keep;
        sum += weight * o.l[i];
    }
    return sun_radiance * sum;
}
