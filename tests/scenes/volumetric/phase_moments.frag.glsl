// Row 0: single HG lobe with g from g_values / g_values_more. Row 1: dual lobe phaseDualHG(g, -g/2, 0.3).
// Writes r = integral of p over mu = cos(theta) in [-1, 1], g = integral of mu p; the test multiplies
// by 2 pi (azimuthal symmetry) with numpy's pi, so a wrong PHASE_PI in lib/phase.glsl does not cancel.
// midpoint rule with 64000 samples (llvmpipe ends loops after 65535 iterations in all), summed in
// blocks to keep float32 rounding small.
#include "lib/phase.glsl"

const int BLOCKS = 256;
const int BLOCK_SAMPLES = 250;
const int SAMPLES = BLOCKS * BLOCK_SAMPLES;

void main() {
    int column = int(gl_FragCoord.x);
    float g = column < 3 ? g_values[column] : g_values_more[column - 3];
    bool dual = int(gl_FragCoord.y) == 1;
    float dmu = 2.0 / float(SAMPLES);
    float integral = 0.0, mean_cosine = 0.0;
    for (int b = 0; b < BLOCKS; ++b) {
        float block_integral = 0.0, block_mean_cosine = 0.0;
        for (int i = 0; i < BLOCK_SAMPLES; ++i) {
            float mu = -1.0 + (float(b * BLOCK_SAMPLES + i) + 0.5) * dmu;
            float p = dual ? phaseDualHG(mu, g, -0.5 * g, 0.3) : phaseHG(mu, g);
            block_integral += p;
            block_mean_cosine += mu * p;
        }
        integral += block_integral;
        mean_cosine += block_mean_cosine;
    }
    fragColor = vec4(integral * dmu, mean_cosine * dmu, 0.0, 1.0);
}
