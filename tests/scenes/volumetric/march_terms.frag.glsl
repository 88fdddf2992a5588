// Test program: the terms of glsl/volumetric/march.glsl at one sample point per pixel.
// Pixel (i, j) (gl_FragCoord = (i + 0.5, j + 0.5)) samples p = (grid_scale * (i + 0.5) + 0.11,
// cloud_bottom - 0.1 + (j + 0.5) / height * (cloud_top - cloud_bottom + 0.2), 0.23 * (i + 0.5) + 0.7)
// (the layer and a little outside it), looking along a view ray with cos_theta = -1 + 2 (i + 0.5) / width
// to the sun.
// OUTPUT_DENSITY: r = cloudDensity(p, false), g = cloudDensity(p, true), b = lightOpticalDepth(p, sun),
//                 a = heightFraction(p.y).
// else:           rgb = inScattered(p, cloudDensity(p, true), sun, cos_theta, phaseDualHG(cos_theta, ...)).
#include "volumetric/march.glsl"

void main() {
    vec2 cell = gl_FragCoord.xy;
    vec3 p = vec3(grid_scale * cell.x + 0.11,
                  cloud_bottom - 0.1 + cell.y / iResolution.y * (cloud_top - cloud_bottom + 0.2),
                  0.23 * cell.x + 0.7);
    vec3 sun = normalize(sun_dir);
#ifdef OUTPUT_DENSITY
    fragColor = vec4(cloudDensity(p, false), cloudDensity(p, true), lightOpticalDepth(p, sun), heightFraction(p.y));
#else
    float cos_theta = -1.0 + 2.0 * cell.x / iResolution.x;
    float phase = phaseDualHG(cos_theta, g_forward, g_back, back_scatter);
    float light_depth;
        fragColor = vec4(inScattered(p, cloudDensity(p, true), sun, cos_theta, phase, light_depth), 1.0);
#endif
}
