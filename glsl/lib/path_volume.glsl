// Unbiased volumetric path tracing of a heterogeneous medium in an axis-aligned box lit by a
// directional sun, black background. No #version, no main. Needs lib/phase.glsl, lib/volume.glsl.
// Free flights by delta (Woodcock) tracking, the sun's transmittance (next-event estimation at every
// collision) by ratio tracking, both walking a coarse grid of per-cell majorants so that empty cells
// cost one step; Henyey-Greenstein importance sampling; Russian roulette on the path throughput.
// The including file defines, before including this one:
//   PATH_BOX_MIN, PATH_BOX_MAX      vec3 corners of the medium's box, scene units
//   float pathExtinction(vec3 p)    sigma_t(p) >= 0 in 1/unit, p inside the box
//   float pathMajorant(ivec3 cell)  an upper bound of pathExtinction over that cell of the grid
//   ivec3 pathMajorantCells()       the majorant grid's resolution over the box
// Conventions as lib/phase.glsl: d points away from the camera, cos_theta = dot(d, direction toward
// the light); sun: unit vector toward the sun, irradiance: the sun's irradiance on a surface facing it.

// Every loop iteration of one invocation (walk steps and bounces) counts against this budget:
// llvmpipe ends a shader's loops after 65,535 iterations in total, summed over all loops. A sample
// during which it runs out is cut; the caller drops it (pathBudgetExhausted) instead of counting a
// truncated, too dark path.
#ifndef PATH_ITERATION_BUDGET
#define PATH_ITERATION_BUDGET 60000
#endif
int path_budget = PATH_ITERATION_BUDGET;
bool pathBudgetExhausted() { return path_budget <= 0; }

// PCG hash as a stream (O'Neill's RXS-M-XS output): next uint of `state`.
uint pathRandomU32(inout uint state) {
    state = state * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Uniform float in [0, 1).
float pathRandom(inout uint state) { return float(pathRandomU32(state) >> 8) * (1.0 / 16777216.0); }

// Exponential optical depth with mean 1: -log(1 - u), u in [0, 1).
float pathRandomOpticalDepth(inout uint state) { return -log(1.0 - pathRandom(state)); }

// State of a 3D DDA walk through the majorant grid along a ray from p (inside the box).
struct MajorantWalk { ivec3 cell; ivec3 step; vec3 t_next; vec3 t_delta; float t_exit; };

MajorantWalk startMajorantWalk(vec3 p, vec3 d) {
    ivec3 cells = pathMajorantCells();
    vec3 cell_size = (PATH_BOX_MAX - PATH_BOX_MIN) / vec3(cells);
    MajorantWalk w;
    w.cell = clamp(ivec3(floor((p - PATH_BOX_MIN) / cell_size)), ivec3(0), cells - 1);
    w.step = ivec3(sign(d));
    vec3 safe_d = mix(d, vec3(1e-30), equal(d, vec3(0.0)));
    vec3 boundary = PATH_BOX_MIN + (vec3(w.cell) + step(0.0, d)) * cell_size;
    w.t_next = mix(max((boundary - p) / safe_d, 0.0), vec3(1e30), equal(d, vec3(0.0)));
    w.t_delta = mix(cell_size / abs(safe_d), vec3(1e30), equal(d, vec3(0.0)));
    w.t_exit = distanceToBoxExit(p, d, PATH_BOX_MIN, PATH_BOX_MAX);
    return w;
}

// Distance along the ray where the current cell ends (or the box does).
float majorantCellEnd(MajorantWalk w) { return min(min(min(w.t_next.x, w.t_next.y), w.t_next.z), w.t_exit); }

// Into the next cell; false when that leaves the grid.
bool advanceMajorantWalk(inout MajorantWalk w) {
    if (w.t_next.x <= w.t_next.y && w.t_next.x <= w.t_next.z) { w.cell.x += w.step.x; w.t_next.x += w.t_delta.x; }
    else if (w.t_next.y <= w.t_next.z) { w.cell.y += w.step.y; w.t_next.y += w.t_delta.y; }
    else { w.cell.z += w.step.z; w.t_next.z += w.t_delta.z; }
    return all(greaterThanEqual(w.cell, ivec3(0))) && all(lessThan(w.cell, pathMajorantCells()));
}

// Delta tracking from p along unit d: distance to the first real collision, or -1 when the ray
// leaves the box first. Tentative collisions at rate mu (the cell's majorant) are real with
// probability sigma_t / mu; the exponential's memorylessness carries the leftover optical depth
// across cells.
float deltaTrack(vec3 p, vec3 d, inout uint rng) {
    MajorantWalk w = startMajorantWalk(p, d);
    float t = 0.0;
    float tau = pathRandomOpticalDepth(rng);
    while (--path_budget > 0) {
        float cell_end = majorantCellEnd(w);
        float mu = pathMajorant(w.cell);
        if (mu * (cell_end - t) > tau) {
            t += tau / mu;
            if (pathRandom(rng) * mu < pathExtinction(p + d * t)) return t;
            tau = pathRandomOpticalDepth(rng);
            continue;
        }
        tau -= mu * (cell_end - t);
        t = cell_end;
        if (t >= w.t_exit || !advanceMajorantWalk(w)) return -1.0;
    }
    return -1.0;
}

// Ratio tracking from p along unit d to the box boundary: an unbiased estimate of the transmittance,
// the product of (1 - sigma_t / mu) over tentative collisions, with Russian roulette below 0.1.
float ratioTrackTransmittance(vec3 p, vec3 d, inout uint rng) {
    MajorantWalk w = startMajorantWalk(p, d);
    float t = 0.0, transmittance = 1.0;
    float tau = pathRandomOpticalDepth(rng);
    while (--path_budget > 0) {
        float cell_end = majorantCellEnd(w);
        float mu = pathMajorant(w.cell);
        if (mu * (cell_end - t) > tau) {
            t += tau / mu;
            transmittance *= saturate(1.0 - pathExtinction(p + d * t) / mu);
            if (transmittance < 0.1) {
                if (pathRandom(rng) >= 0.5) return 0.0;
                transmittance *= 2.0;
            }
            tau = pathRandomOpticalDepth(rng);
            continue;
        }
        tau -= mu * (cell_end - t);
        t = cell_end;
        if (t >= w.t_exit || !advanceMajorantWalk(w)) return transmittance;
    }
    return 0.0;
}

// A direction drawn from the HG lobe of asymmetry g around unit d (pdf = phaseHG(dot(d, result), g)).
vec3 sampleHG(vec3 d, float g, inout uint rng) {
    float u = pathRandom(rng), phi = 2.0 * PHASE_PI * pathRandom(rng);
    float cos_theta;
    if (abs(g) < 1e-3) cos_theta = 1.0 - 2.0 * u;
    else {
        float s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
        cos_theta = clamp((1.0 + g * g - s * s) / (2.0 * g), -1.0, 1.0);
    }
    float sin_theta = sqrt(max(0.0, 1.0 - cos_theta * cos_theta));
    // Orthonormal basis around d (Duff et al. 2017).
    float sgn = d.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sgn + d.z), b = d.x * d.y * a;
    vec3 t1 = vec3(1.0 + sgn * d.x * d.x * a, sgn * b, -sgn * d.x), t2 = vec3(b, sgn + d.y * d.y * a, -d.y);
    return normalize(sin_theta * (cos(phi) * t1 + sin(phi) * t2) + cos_theta * d);
}

// One path sample of the radiance reaching the camera along (ro, unit rd). Each real collision
// scatters (weight albedo) and adds the sun by next-event estimation; max_bounces collisions at most
// (1 = single scattering, <= 0 = no limit). Paths that leave the box see black: the sun is a delta
// light, reached only through next-event estimation.
float pathRadiance(vec3 ro, vec3 rd, vec3 sun, float irradiance, float albedo, float g, int max_bounces,
                   inout uint rng) {
    float t_enter, t_exit;
    if (!intersectBox(ro, rd, PATH_BOX_MIN, PATH_BOX_MAX, t_enter, t_exit)) return 0.0;
    vec3 p = ro + rd * t_enter, d = rd;
    float throughput = 1.0, radiance = 0.0;
    for (int bounce = 1; --path_budget > 0; ++bounce) {
        float t = deltaTrack(p, d, rng);
        if (t < 0.0) break;
        p += d * t;
        throughput *= albedo;
        radiance += throughput * irradiance * phaseHG(dot(d, sun), g) * ratioTrackTransmittance(p, sun, rng);
        if (max_bounces > 0 && bounce >= max_bounces) break;
        // Russian roulette keeps the weight at 0.5 once it falls below: unbiased, and a path in a
        // high-albedo medium ends with probability about 1 - albedo per bounce.
        if (throughput < 0.5) {
            if (pathRandom(rng) >= 2.0 * throughput) break;
            throughput = 0.5;
        }
        d = sampleHG(d, g, rng);
    }
    return radiance;
}
