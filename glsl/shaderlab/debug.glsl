// printf and assert inside shaders.
//
//     printf("t=%f steps=%d p=%v3f", t, steps, p);
//     assert(density >= 0.0);
//
// GLSL has neither strings nor variadic functions, so the planner rewrites every printf and assert
// call of a program that includes this file before the driver sees it: the format string stays in
// Python (a table keyed by call id, with the file and line of the call), and the call becomes a
// call of a generated function that writes the values' bits into the storage buffer below. A
// program that does not include this file is compiled exactly as written.
//
// Conversions: %f %e %g (float), %d %i (int), %u %x (uint), %b (bool), %v2f %v3f %v4f (vecN),
// %v2d %v3d %v4d (ivecN), %v2u %v3u %v4u (uvecN), %% (a percent sign); flags, width and precision
// as in C (%.3f, %8.2e). A fragment stage prints at the one pixel chosen (`render --printf X,Y`),
// a compute stage in every invocation or the one chosen (`--printf-id X,Y,Z`), a vertex stage in
// every vertex; the first 256 records of a pass are kept and the rest counted.
//
// The buffer, in 32-bit words: [0] printf records, [1] failed asserts recorded; from word 4 one
// failure counter per call id; from word 516 the failed asserts, [call, x, y, z] each; from word
// 4612 the printf records, 36 words each: [call, value words, x, y, z, values...].
// Without storage buffers (below OpenGL 4.3) only full-screen passes print, through an extra draw
// (the #else branch); include this file before any code that reads gl_FragCoord.

const uint SHADERLAB_DEBUG_NONE = 0xFFFFFFFFu;

#if __VERSION__ >= 430
#ifdef buffer  // a Shadertoy file's `buffer` is a plain name, renamed by a define: not here
#undef buffer
#define SHADERLAB_DEBUG_RENAMED_BUFFER
#endif
layout(std430, binding = 7) buffer ShaderlabDebug {
    uint shaderlab_debug_words[];
};
#ifdef SHADERLAB_DEBUG_RENAMED_BUFFER
#define buffer shaderlab_buffer
#endif
uniform ivec3 shaderlab_debug_at;  // the invocation that prints; x = -1: every one, x = -2: none

const uint SHADERLAB_DEBUG_COUNTERS = 4u;
const uint SHADERLAB_DEBUG_ASSERTS = 516u;
const uint SHADERLAB_DEBUG_ASSERT_CAPACITY = 1024u;
const uint SHADERLAB_DEBUG_PRINTS = 4612u;
const uint SHADERLAB_DEBUG_PRINT_CAPACITY = 256u;
const uint SHADERLAB_DEBUG_SLOT = 36u;

ivec3 shaderlab_debug_coord() {
#if defined(SHADERLAB_COMPUTE)
    return ivec3(gl_GlobalInvocationID);
#elif defined(SHADERLAB_FRAGMENT)
    return ivec3(ivec2(gl_FragCoord.xy), 0);
#else
    return ivec3(gl_VertexID, gl_InstanceID, 0);
#endif
}

bool shaderlab_debug_chosen() {
#if defined(SHADERLAB_COMPUTE) || defined(SHADERLAB_FRAGMENT)
    return shaderlab_debug_at.x == -1 || all(equal(shaderlab_debug_coord(), shaderlab_debug_at));
#else
    return true;
#endif
}

// The first value word of a new record of call `call`, or SHADERLAB_DEBUG_NONE when this
// invocation does not print or the records are full.
uint shaderlab_printf_begin(uint call, uint words) {
    if (!shaderlab_debug_chosen()) return SHADERLAB_DEBUG_NONE;
    uint index = atomicAdd(shaderlab_debug_words[0], 1u);
    if (index >= SHADERLAB_DEBUG_PRINT_CAPACITY) return SHADERLAB_DEBUG_NONE;
    uint base = SHADERLAB_DEBUG_PRINTS + index * SHADERLAB_DEBUG_SLOT;
    ivec3 c = shaderlab_debug_coord();
    shaderlab_debug_words[base] = call;
    shaderlab_debug_words[base + 1u] = words;
    shaderlab_debug_words[base + 2u] = uint(c.x);
    shaderlab_debug_words[base + 3u] = uint(c.y);
    shaderlab_debug_words[base + 4u] = uint(c.z);
    return base + 5u;
}

void shaderlab_assert(bool ok, uint call) {
    if (ok) return;
    atomicAdd(shaderlab_debug_words[SHADERLAB_DEBUG_COUNTERS + call], 1u);
    uint index = atomicAdd(shaderlab_debug_words[1], 1u);
    if (index >= SHADERLAB_DEBUG_ASSERT_CAPACITY) return;
    uint base = SHADERLAB_DEBUG_ASSERTS + index * 4u;
    ivec3 c = shaderlab_debug_coord();
    shaderlab_debug_words[base] = call;
    shaderlab_debug_words[base + 1u] = uint(c.x);
    shaderlab_debug_words[base + 2u] = uint(c.y);
    shaderlab_debug_words[base + 3u] = uint(c.z);
}
#else
// Without storage buffers (OpenGL < 4.3), a full-screen pass prints at the chosen pixel through an
// extra draw into a small float target: with shaderlab_probe set, every fragment of that draw runs
// as the chosen pixel, keeps the records in the array below and writes two of its words, 16 bits
// per channel, into its texel. Records are [call, value words, values...].
uniform bool shaderlab_probe;
uniform ivec3 shaderlab_debug_at;
const uint SHADERLAB_DEBUG_PROBE_WORDS = 254u;
uint shaderlab_debug_words[SHADERLAB_DEBUG_PROBE_WORDS];
uint shaderlab_debug_used = 0u;  // words of the array written
uint shaderlab_debug_records = 0u;
uint shaderlab_debug_dropped = 0u;

uint shaderlab_printf_begin(uint call, uint words) {
    if (!shaderlab_probe) return SHADERLAB_DEBUG_NONE;
    if (shaderlab_debug_used + 2u + words > SHADERLAB_DEBUG_PROBE_WORDS) {
        shaderlab_debug_dropped += 1u;
        return SHADERLAB_DEBUG_NONE;
    }
    uint base = shaderlab_debug_used;
    shaderlab_debug_words[base] = call;
    shaderlab_debug_words[base + 1u] = words;
    shaderlab_debug_used += 2u + words;
    shaderlab_debug_records += 1u;
    return base + 2u;
}

// Word i of the probe's output: the record count, the records dropped, then the array.
uint shaderlab_probe_word(int i) {
    if (i == 0) return shaderlab_debug_records;
    if (i == 1) return shaderlab_debug_dropped;
    return uint(i - 2) < shaderlab_debug_used ? shaderlab_debug_words[i - 2] : 0u;
}

// The probe target's texel `texel` (the draw's own pixel column): words 2 * texel and 2 * texel + 1.
vec4 shaderlab_probe_texel(int texel) {
    int t = 2 * texel;
    uint a = shaderlab_probe_word(t), b = shaderlab_probe_word(t + 1);
    return vec4(float(a & 0xFFFFu), float(a >> 16), float(b & 0xFFFFu), float(b >> 16));
}
#endif

// The planner puts the generated function of each printf call on the next line.
SHADERLAB_DEBUG_CALLS
