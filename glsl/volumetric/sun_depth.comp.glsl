// Bakes the fast light march of volumetric_clouds into the 3D target `sun_depth` (march.glsl,
// SUN_DEPTH: the grid's layout and why it holds): at each node of a grid fixed in the clouds'
// wind-blown frame, about the camera, the density (with its detail, LIGHT_MARCH_DETAIL) integrated toward the sun
// (fastLightPath, no early stop) at density 1, km; the last layer holds the grid's centre.
#define MARCH_FAST_ONLY 1
#define SUN_DEPTH_BAKE 1
#define CLOUD_DENSITY 1.0  // the march scales by `density`
#include "march.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

void main() {
    ivec3 texel = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(texel, uImageSize))) return;
    int levels = sunDepthLevels(uImageSize);
    vec2 centre = uCameraPos.xz + windOffset().xz;  // the camera in the wind's frame, now
    if (texel.z == levels) {  // the header
        imageStore(sun_depth, texel, vec4(texel.x == 0 ? centre.x : texel.x == 1 ? centre.y : 0.0));
        return;
    }
    vec2 q = centre + sunDepthUnwarp(2.0 * (vec2(texel.xy) + 0.5) / vec2(uImageSize.xy) - 1.0) * sunDepthHalfSize();
    float height = mix(cloud_bottom, cloud_top, float(texel.z) / float(max(levels - 1, 1)));
    vec3 p = pointAtAltitude(q - windOffset().xz, height);  // the node in the scene's frame, now
    imageStore(sun_depth, texel, vec4(fastLightPath(p, normalize(sun_dir), 1e30)));
}
