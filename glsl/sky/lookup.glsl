// Reading the sky's look-up tables (samplers `transmittance`, `multiscattering`). No main.
// Needs atmosphere.glsl.

// Transmittance from radius r along mu to space; 0 where the ground is in the way.
vec3 transmittanceToSpace(float r, float mu) {
    if (hitsGround(r, mu)) return vec3(0.0);
    return texture(transmittance, transmittanceUv(r, mu)).rgb;
}

#ifndef SKY_BAKING_MULTISCATTERING  // (the bake writes that table, so it cannot read it)
// Hillaire's multiple-scattering term Psi_ms at radius r for the sun at cos-zenith mu_sun.
vec3 multipleScattering(float r, float mu_sun) {
    vec2 uv = vec2(0.5 + 0.5 * mu_sun, saturate((r - BOTTOM_RADIUS) / (TOP_RADIUS - BOTTOM_RADIUS)));
    return texture(multiscattering, uv).rgb;
}
#endif
