// Tone maps the linear `radiance` target to the screen: exposure, ACES filmic curve, sRGB encoding.
// With TONEMAP_UPSAMPLE the target may be smaller than the screen and is read bilinearly (its
// filter must be linear): volumetric_clouds_temporal_half upsamples its half-resolution history here,
// in the same pass, instead of in one more full-resolution pass.
#include "lib/common.glsl"

// Narkowicz's fit of the ACES filmic curve: linear radiance (>= 0) to display-referred [0, 1].
vec3 acesFilmic(vec3 x) { return saturate((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)); }

// Linear [0, 1] to sRGB-encoded [0, 1].
vec3 encodeSrgb(vec3 c) { return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c)); }

void main() {
#ifdef TONEMAP_UPSAMPLE
    vec3 linear = max(textureLod(radiance, gl_FragCoord.xy / iResolution.xy, 0.0).rgb, 0.0);
#else
    vec3 linear = max(texelFetch(radiance, ivec2(gl_FragCoord.xy), 0).rgb, 0.0);
#endif
    fragColor = vec4(encodeSrgb(acesFilmic(linear * exposure)), 1.0);
}
