// The sunlight kernel of volumetric_clouds (ms_model 2): the light of orders >= 2 of the cloud
// layer's march. No main. Included by march.glsl after the density, the light marches and the sky.

// ms_model 2, the sunlight kernel: the sun's light of orders >= 2 at a sample p, as the source
// radiance the view march integrates (beside the exact single scattering and the ambient sky term).
// Multiply scattered light in a cloud of albedo near 1 diffuses: what reaches p entered the cloud
// anywhere within a few transport lengths of it (1 / (sigma_t (1 - albedo g)) is about 0.07 km at
// density 1), beside it as well as toward the sun. So the sun's transmittance is gathered over p and
// MS_KERNEL_POINTS points ms_radius km from it along the six axis directions, each seen through
// ms_decay of its optical depth toward the sun (diffused light fades more slowly with depth than the
// direct beam: the diffusion length's exp(-tau sqrt(3 (1 - albedo) (1 - albedo g))) is exp(-0.19 tau)
// for the scene's medium), a point outside the cloud weighted by ms_escape (light reaching the
// cloud's edge escapes); the sum is scattered toward the eye by the dual-lobe phase with its
// asymmetries scaled by ms_anisotropy (diffused light has lost most of the beam's direction) and
// scaled by ms_strength (1 + MS_KERNEL_HIGH_SUN sun.y). Its constants were chosen against the path
// tracer (volumetric_clouds_path, docs/validation-light.md).
#ifndef MS_KERNEL_POINTS
#define MS_KERNEL_POINTS 6
#endif
// How much more of the sun's multiply scattered light reaches a sample as the sun climbs, per unit of
// sun.y (the sun's irradiance on the layer's horizontal tops). A high sun lights every cloud top over
// its whole area, and that light diffuses down and sideways from farther than the kernel's points
// reach, while a low sun's light enters the sides the points see: with one strength the kernel left
// the clouds 13-19 % too dark at 70 degrees and right at 5 (docs/validation-light.md).
#ifndef MS_KERNEL_HIGH_SUN
#define MS_KERNEL_HIGH_SUN 1.5
#endif
vec3 msKernelDirection(int k) {
    vec3 axis = k % 3 == 0 ? vec3(1.0, 0.0, 0.0) : k % 3 == 1 ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0);
    return k < 3 ? axis : -axis;
}

// Kernel point k about p, and its weight: ms_escape outside the cloud.
vec3 msKernelPoint(vec3 p, int k) { return p + msKernelDirection(k) * ms_radius; }
float msKernelWeight(vec3 q) { return ms_escape < 1.0 && cloudDensity(q, false) <= 0.0 ? ms_escape : 1.0; }
// The sun's light through ms_decay of an optical depth toward it.
float msKernelTerm(float light_depth) { return exp(-ms_decay * light_depth); }
// The sunlight reaching the cloud layer at p before the clouds: with PHYSICAL_SKY through the air above.
vec3 sunAbove(vec3 p, vec3 sun) {
#ifdef PHYSICAL_SKY
    vec3 q = atmospherePoint(p);
    return sun_color * sun_intensity * transmittanceToSpace(length(q), dot(q, sun) / length(q));
#else
    return sun_color * sun_intensity;
#endif
}

// The source radiance at p of a kernel sum (msKernelTerm at p plus the weighted terms of its points).
vec3 msKernelRadiance(vec3 p, vec3 sun, float kernel_sum, float cos_theta) {
    return sunAbove(p, sun) * ms_strength * (1.0 + MS_KERNEL_HIGH_SUN * max(sun.y, 0.0)) * kernel_sum / float(MS_KERNEL_POINTS + 1)
         * phaseDualHG(cos_theta, ms_anisotropy * g_forward, ms_anisotropy * g_back, back_scatter);
}
