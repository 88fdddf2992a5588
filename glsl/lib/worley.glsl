// Tileable 3D Worley (cellular) and gradient noise for baking cloud textures (paper sec. 3.2.1).
// No #version, no main. Needs lib/common.glsl (hash_u32, hash_to_unit).
// Conventions: p is a texture coordinate with period 1 on every axis; `cells` is the number of
// cells (one feature point each) per period; `salt` selects an independent set of feature points.

// Lattice cell wrapped into [0, cells) per axis (GLSL's % is undefined for negative operands).
ivec3 wrapCell(ivec3 cell, int cells) { return cell - cells * ivec3(floor(vec3(cell) / float(cells))); }

// Feature point of lattice cell `cell` (wrapped into [0, cells)) as an offset in [0, 1)^3 within the cell.
vec3 worleyFeatureOffset(ivec3 cell, int cells, uint salt) {
    ivec3 c = wrapCell(cell, cells);
    uint index = uint(c.x + cells * (c.y + cells * c.z));
    uint base = hash_u32(salt * 0x9E3779B9u + uint(cells)) + 3u * index;
    return vec3(hash_to_unit(base), hash_to_unit(base + 1u), hash_to_unit(base + 2u));
}

// F1: distance from p to the nearest feature point, in cell units (0 at a point, typically < 1).
float worleyF1(vec3 p, int cells, uint salt) {
    vec3 q = p * float(cells);
    ivec3 home = ivec3(floor(q));
    vec3 local = q - vec3(home);
    float nearest2 = 1e9;
    for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
    for (int x = -1; x <= 1; ++x) {
        ivec3 offset = ivec3(x, y, z);
        vec3 d = vec3(offset) + worleyFeatureOffset(home + offset, cells, salt) - local;
        nearest2 = min(nearest2, dot(d, d));
    }
    return sqrt(nearest2);
}

// Inverted F1 clamped to [0, 1]: 1 at feature points, falling to 0 one cell away (billowy blobs).
float worleyInverted(vec3 p, int cells, uint salt) { return clamp(1.0 - worleyF1(p, cells, salt), 0.0, 1.0); }

// Three octaves of inverted Worley at cells, 2 cells, 4 cells with weights 0.625, 0.25, 0.125 (sum 1).
// Octave o uses salt + o so the octaves are independent.
float worleyFbm(vec3 p, int cells, uint salt) {
    return 0.625 * worleyInverted(p, cells, salt)
         + 0.25 * worleyInverted(p, 2 * cells, salt + 1u)
         + 0.125 * worleyInverted(p, 4 * cells, salt + 2u);
}

// Unit gradient of a tileable lattice point (wrapped into [0, cells)).
vec3 gradientAt(ivec3 cell, int cells, uint salt) {
    ivec3 c = wrapCell(cell, cells);
    uint h = hash_u32(salt * 0x85EBCA6Bu + uint(c.x + cells * (c.y + cells * c.z)));
    float z = hash_to_unit(h) * 2.0 - 1.0;
    float a = hash_to_unit(h ^ 0x5bd1e995u) * 6.28318530718;
    float r = sqrt(1.0 - z * z);
    return vec3(r * cos(a), r * sin(a), z);
}

// Tileable gradient (Perlin) noise in about [-1, 1] with `cells` lattice cells per period.
float perlinTileable(vec3 p, int cells, uint salt) {
    vec3 q = p * float(cells);
    ivec3 i0 = ivec3(floor(q));
    vec3 f = q - vec3(i0);
    vec3 u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    float corners[8];
    for (int k = 0; k < 8; ++k) {
        ivec3 o = ivec3(k & 1, (k >> 1) & 1, (k >> 2) & 1);
        corners[k] = dot(gradientAt(i0 + o, cells, salt), f - vec3(o));
    }
    float x00 = mix(corners[0], corners[1], u.x), x10 = mix(corners[2], corners[3], u.x);
    float x01 = mix(corners[4], corners[5], u.x), x11 = mix(corners[6], corners[7], u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z) * 1.5;
}

// Perlin fbm mapped to [0, 1] (stretched so the middle 98 % spans most of it): `octaves` octaves from
// `cells` cells, doubling frequency, halving amplitude.
float perlinFbm01(vec3 p, int cells, int octaves, uint salt) {
    float sum = 0.0, amplitude = 0.5, total = 0.0;
    for (int o = 0; o < octaves; ++o) {
        sum += amplitude * perlinTileable(p, cells << o, salt + uint(o));
        total += amplitude;
        amplitude *= 0.5;
    }
    return clamp(0.5 + 1.1 * sum / total, 0.0, 1.0);
}

// Perlin-Worley (Schneider 2015): Perlin fbm lifted toward 1 inside Worley blobs, in [0, 1]; the
// Worley part gives billowy edges, the Perlin part connected shapes.
float perlinWorley(float perlin01, float worley01) {
    return clamp(remap(perlin01, -worley01, 1.0, 0.0, 1.0), 0.0, 1.0);
}
