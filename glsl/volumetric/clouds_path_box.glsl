// The medium of the path-traced cloud reference (volumetric_clouds_path): the cloud layer within
// max_distance of the camera (the march's reach), in the box around it. No main. Needs march.glsl.
#define PATH_BOX_MIN vec3(uCameraPos.x - max_distance, cloud_bottom, uCameraPos.z - max_distance)
#define PATH_BOX_MAX vec3(uCameraPos.x + max_distance, cloud_top, uCameraPos.z + max_distance)
