// Background sky from six face images (a skybox), for scenes that name them as 2D targets
// sky_px, sky_nx, sky_py, sky_ny, sky_pz, sky_nz. Faces follow OpenGL's cube-map convention
// (spec table 8.19), with each image's first row at its top as cube-map face files are drawn.
#include "lib/camera.glsl"

// dir: world view direction (any length); returns the colour of the face texel it points at.
vec3 cube_face_sample(vec3 dir) {
    vec3 a = abs(dir);
    vec2 sc_tc;
    float major;
    int face;
    if (a.x >= a.y && a.x >= a.z) {
        major = a.x;
        face = dir.x > 0.0 ? 0 : 1;
        sc_tc = dir.x > 0.0 ? vec2(-dir.z, -dir.y) : vec2(dir.z, -dir.y);
    } else if (a.y >= a.z) {
        major = a.y;
        face = dir.y > 0.0 ? 2 : 3;
        sc_tc = dir.y > 0.0 ? vec2(dir.x, dir.z) : vec2(dir.x, -dir.z);
    } else {
        major = a.z;
        face = dir.z > 0.0 ? 4 : 5;
        sc_tc = dir.z > 0.0 ? vec2(dir.x, -dir.y) : vec2(-dir.x, -dir.y);
    }
    vec2 st = 0.5 * (sc_tc / major + 1.0);
    // The loader puts an image's top row at texture t = 1; cube-map t = 0 is the top row.
    vec2 uv = vec2(st.x, 1.0 - st.y);
    if (face == 0) return texture(sky_px, uv).rgb;
    if (face == 1) return texture(sky_nx, uv).rgb;
    if (face == 2) return texture(sky_py, uv).rgb;
    if (face == 3) return texture(sky_ny, uv).rgb;
    if (face == 4) return texture(sky_pz, uv).rgb;
    return texture(sky_nz, uv).rgb;
}

void main() {
    fragColor = vec4(cube_face_sample(cameraRayDir(gl_FragCoord.xy)), 1.0);
}
