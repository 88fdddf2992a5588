// The medium of the path-traced cloud reference (volumetric_clouds_path): the cloud layer within
// max_distance of the camera (the march's reach), in the box around it. No main. Needs march.glsl.
// With CURVED_EARTH the box reaches down to where the shell's base has dropped at max_distance
// (about max_distance^2 / 2 planet_radius below cloud_bottom: 2 km at 160 km).
#ifdef CURVED_EARTH
#define PATH_BOX_DROP (max_distance * max_distance / (2.0 * planet_radius) + 0.05)
#else
#define PATH_BOX_DROP 0.0
#endif
#define PATH_BOX_MIN vec3(uCameraPos.x - max_distance, cloud_bottom - PATH_BOX_DROP, uCameraPos.z - max_distance)
#define PATH_BOX_MAX vec3(uCameraPos.x + max_distance, cloud_top, uCameraPos.z + max_distance)
