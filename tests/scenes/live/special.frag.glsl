// Quarters of the width: NaN, +Inf, -Inf, then 0.5 (bit patterns, so no compiler folds them away).
void main() {
    int quarter = int(gl_FragCoord.x * 4.0 / iResolution.x);
    float nan_value = uintBitsToFloat(0x7fc00000u);
    float inf_value = uintBitsToFloat(0x7f800000u);
    float v = quarter == 0 ? nan_value : quarter == 1 ? inf_value : quarter == 2 ? -inf_value : 0.5;
    fragColor = vec4(v, 0.25, 0.5, 1.0);
}
