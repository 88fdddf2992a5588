// density_grid, ms_model = 2, last bake: the multiply scattered light field from the second order on,
// fluence (r) and flux (gba) per unit sun irradiance, as the sum of the orders ms_order2 .. ms_order10 of
// ms_scatter.comp.glsl (16^3, read with linear filtering) and a geometric tail: each further order is
// the last one times the ratio of the last two fluences, clamped to [0, ms_tail] (fitted), so the tail
// is order10 * r / (1 - r). Order 1 (ms_order1, 32^3) stays apart: the view takes it as a lobe of its
// own (physical.frag.glsl). Its flux is narrow and runs with the sun's light (|flux| / fluence 0.58, at
// 0.94 of the sun's direction in the front-lit cumulus), the later orders' is broad (0.28, 0.46): one
// lobe about their sum fits neither and turns the diffuse light away from a viewer facing the sun.
// Skipped when ms_model != 2.

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (ms_model != 2 || any(greaterThanEqual(cell, uImageSize))) return;
    vec3 uvw = (vec3(cell) + 0.5) / vec3(uImageSize);
    vec4 sum = vec4(0.0);
    vec4 o2 = texture(ms_order2, uvw);
    vec4 o3 = texture(ms_order3, uvw);
    vec4 o4 = texture(ms_order4, uvw);
    vec4 o5 = texture(ms_order5, uvw);
    vec4 o6 = texture(ms_order6, uvw);
    vec4 o7 = texture(ms_order7, uvw);
    vec4 o8 = texture(ms_order8, uvw);
    vec4 o9 = texture(ms_order9, uvw);
    vec4 o10 = texture(ms_order10, uvw);
    sum = o2 + o3 + o4 + o5 + o6 + o7 + o8 + o9;
    float ratio = o9.r > 0.0 ? clamp(o10.r / o9.r, 0.0, ms_tail) : 0.0;
    imageStore(ms_field, cell, sum + o10 / (1.0 - ratio));
}
