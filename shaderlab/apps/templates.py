"""`shaderlab new NAME --template T`: a starting scene folder that renders out of the box.

Each template is a scene file plus its shaders, small and commented, using the conventions a new
scene needs: `mainImage` or `main`, parameters as `// @param` annotations or `[params]` tables,
ping-pong targets, the camera uniforms and the library's `#include "lib/..."` files, a compute
bake into a 3D target. Nothing is overwritten: an existing, non-empty folder is a UsageError.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..base.errors import UsageError

__all__ = ["TEMPLATES", "new_scene"]

_FULLSCREEN_TOML = """\
title = "@NAME@"
description = "A fullscreen shader with parameters declared in the GLSL file (// @param)."
size = [640, 360]

[[passes]]
kind = "fullscreen"
program = "@NAME@.glsl"
writes = "screen"
"""

_FULLSCREEN_GLSL = """\
// @NAME@: a fullscreen shader. Shadertoy's uniforms (iTime, iResolution, iMouse, ...) are declared
// for you; a parameter is a uniform with an annotation on its line:
//     uniform TYPE NAME; // @param LOW..HIGH = DEFAULT "what it does"     (@color for a colour picker)
// Try: shaderlab live @NAME@/@NAME@.toml, then edit and save this file.
uniform float rings; // @param 1..40 = 10 "Number of rings across the screen"
uniform float speed; // @param 0..4 = 1 "How fast the rings move outward"
uniform float twist; // @param -4..4 = 2 "How much the rings turn with the angle"
uniform vec3 tint; // @color = 0.25, 0.65, 1.0 "Colour of the rings"
uniform bool vignette; // @param = true "Darken the corners"

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;   // y in [-1, 1], square pixels
    float radius = length(uv);
    float angle = atan(uv.y, uv.x);
    float wave = 0.5 + 0.5 * cos(rings * radius * 3.14159 - speed * iTime * 4.0 + twist * angle);
    vec3 color = mix(vec3(0.03, 0.03, 0.06), tint, smoothstep(0.2, 0.8, wave));
    color += 0.25 * vec3(0.5 + 0.5 * uv.x, 0.5 + 0.5 * uv.y, 0.8) * (1.0 - wave);
    if (vignette) color *= 1.0 - 0.25 * dot(uv, uv);
    fragColor = vec4(pow(clamp(color, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
"""

_FEEDBACK_TOML = """\
title = "@NAME@"
description = "Feedback: a ping-pong buffer keeps last frame; a moving dot leaves a fading trail."
size = [480, 270]
frames = 90           # a still render runs 90 frames so the trail is there
fps = 30.0

[params.decay]
default = 0.96
range = [0.5, 1.0]
doc = "How much of the last frame survives each frame (1 = the trail never fades)."

[params.radius]
default = 0.06
range = [0.005, 0.3]
doc = "Radius of the dot, in units of the screen height."

[params.color]
type = "color"
default = [1.0, 0.55, 0.2]
doc = "Colour of the dot."

# Ping-pong: the pass that writes `trail` reads its previous frame through the same name.
[[targets]]
name = "trail"
format = "rgba16f"
ping_pong = true

[[passes]]
name = "trail"
kind = "fullscreen"
program = "trail.glsl"
reads = ["trail"]
writes = "trail"

[[passes]]
name = "show"
kind = "fullscreen"
program = "show.glsl"
reads = ["trail"]
writes = "screen"
"""

_FEEDBACK_TRAIL = """\
// The trail: last frame (texelFetch of `trail`, this pass's own target) faded by `decay`, plus a dot
// moving on a Lissajous curve. `decay`, `radius` and `color` come from [params] in the scene file.
void main() {
    vec3 previous = texelFetch(trail, ivec2(gl_FragCoord.xy), 0).rgb;
    vec2 uv = (2.0 * gl_FragCoord.xy - iResolution.xy) / iResolution.y;
    vec2 center = vec2(1.2 * sin(iTime * 1.3), 0.7 * sin(iTime * 2.1 + 0.5));
    float dot_mask = smoothstep(radius, radius * 0.6, length(uv - center));
    fragColor = vec4(max(previous * decay, color * dot_mask), 1.0);
}
"""

_FEEDBACK_SHOW = """\
// Shows the trail with a gamma curve (the trail target is linear, 16-bit float).
void main() {
    vec3 linear = texture(trail, vUV).rgb;
    fragColor = vec4(pow(clamp(linear + vec3(0.02, 0.02, 0.04), 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
"""

_RAYMARCH_TOML = """\
title = "@NAME@"
description = "Sphere tracing: signed distance functions joined with a smooth minimum, soft shadows."
size = [480, 270]

# The camera gives uCameraPos and uInvViewProjection; in `live`, drag to orbit and scroll to zoom.
[camera]
position = [0.0, 1.2, -4.0]
target = [0.0, 0.4, 0.0]
fov = 45.0

[params.blend]
default = 0.35
range = [0.0, 1.0]
doc = "Smooth-min strength k joining the sphere and the box (0: a hard union)."

[params.sun_dir]
default = [0.5, 0.8, -0.4]
doc = "Direction toward the sun (normalised in the shader)."

[params.color]
type = "color"
default = [0.95, 0.6, 0.35]
doc = "Surface colour."

[[passes]]
kind = "fullscreen"
program = "@NAME@.glsl"
writes = "screen"
"""

_RAYMARCH_GLSL = """\
// Sphere tracing (lib/raymarch.glsl) of a scene made of library SDFs (lib/sdf.glsl).
#include "lib/common.glsl"
#include "lib/sdf.glsl"
#include "lib/raymarch.glsl"

// Signed distance to the whole scene, world units; raymarch.glsl calls it.
float sceneSDF(vec3 p) {
    vec3 bobbing = vec3(0.0, 0.15 * sin(iTime * 1.5), 0.0);
    float sphere = sdSphere(p - vec3(-0.35, 0.55, 0.0) - bobbing, 0.5);
    float box = sdRoundBox(p - vec3(0.45, 0.45, 0.1), vec3(0.4), 0.08);
    float shapes = sminPolynomial(sphere, box, blend);
    float ground = p.y;
    return min(shapes, ground);
}

// A ray from the camera through this pixel (world space), from the inverse view-projection.
vec3 cameraRay(vec2 fragCoord) {
    vec2 ndc = fragCoord / iResolution.xy * 2.0 - 1.0;
    vec4 nearPoint = uInvViewProjection * vec4(ndc, -1.0, 1.0);
    vec4 farPoint = uInvViewProjection * vec4(ndc, 1.0, 1.0);
    return normalize(farPoint.xyz / farPoint.w - nearPoint.xyz / nearPoint.w);
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec3 ro = uCameraPos;
    vec3 rd = cameraRay(fragCoord);
    vec3 sun = normalize(sun_dir);
    vec3 result = skyColor(rd, sun);
    float t = sphereTrace(ro, rd, 30.0, 160, 1e-4);
    if (t > 0.0) {
        vec3 p = ro + rd * t;
        vec3 n = tetrahedronNormal(p, 1e-3);
        float shadow = softShadow(p + n * 2e-3, sun, 0.01, 8.0, 16.0);
        vec3 albedo = p.y < 1e-3 ? vec3(0.55 + 0.1 * mod(floor(p.x * 2.0) + floor(p.z * 2.0), 2.0)) : color;
        vec3 ambient = vec3(0.25, 0.32, 0.45) * (0.6 + 0.4 * n.y);
        result = albedo * (vec3(1.0, 0.95, 0.85) * diffuse(n, sun) * shadow + ambient);
        result = mix(result, skyColor(rd, sun), 1.0 - exp(-0.02 * t * t));   // distance fog
    }
    fragColor = vec4(pow(saturate(result), vec3(1.0 / 2.2)), 1.0);
}
"""

_VOLUME_TOML = """\
title = "@NAME@"
description = "A volume: a compute pass bakes 3D noise once; a ray march integrates Beer-Lambert and HG single scattering."
size = [480, 270]

[camera]
position = [0.0, 0.3, -3.2]
target = [0.0, 0.0, 0.0]
fov = 45.0

# A 3D target written once by a compute pass, then sampled with trilinear filtering.
[[targets]]
name = "noise"
kind = "3d"
size = [48, 48, 48]
format = "r16f"
wrap = "repeat"

[[passes]]
name = "bake noise"
kind = "compute"
program = "bake.comp.glsl"
writes = "noise"
when = "once"

[[passes]]
name = "march"
kind = "fullscreen"
program = "march.glsl"
reads = ["noise"]
writes = "screen"
"""

_VOLUME_BAKE = """\
// Tileable value-noise fbm into the 3D target `noise` (declared for you as an image3D), run once.
#include "lib/common.glsl"
layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

float lattice(ivec3 c, int period) {
    ivec3 w = ((c % period) + period) % period;
    return hash_to_unit(uint(w.x) + 131u * uint(w.y) + 17161u * uint(w.z) + uint(period) * 7919u);
}

float valueNoise(vec3 p, int period) {
    ivec3 c = ivec3(floor(p));
    vec3 f = fract(p);
    vec3 u = f * f * (3.0 - 2.0 * f);
    float v = 0.0;
    for (int i = 0; i < 8; i++) {
        ivec3 o = ivec3(i & 1, (i >> 1) & 1, (i >> 2) & 1);
        vec3 w = mix(1.0 - u, u, vec3(o));
        v += w.x * w.y * w.z * lattice(c + o, period);
    }
    return v;
}

void main() {
    ivec3 texel = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(texel, uImageSize))) return;
    vec3 p = (vec3(texel) + 0.5) / vec3(uImageSize);
    float sum = 0.0, amplitude = 0.5;
    for (int octave = 0; octave < 4; octave++) {
        int period = 4 << octave;
        sum += amplitude * valueNoise(p * float(period), period);
        amplitude *= 0.5;
    }
    imageStore(noise, texel, vec4(sum / 0.9375));
}
"""

_VOLUME_MARCH = """\
// Ray march through a noisy sphere of medium: transmittance exp(-sigma_t * d) (Beer-Lambert),
// single scattering of a directional sun with the Henyey-Greenstein phase (lib/phase.glsl) and
// a light march toward the sun. Parameters are annotated below.
#include "lib/common.glsl"
#include "lib/phase.glsl"

uniform float sigma_t; // @param 0..40 = 10 "Extinction per unit length where the density is 1"
uniform float albedo; // @param 0..1 = 0.9 "Scattering albedo sigma_s / sigma_t"
uniform float g; // @param -0.95..0.95 = 0.3 "Henyey-Greenstein asymmetry: < 0 back, > 0 forward scattering"
uniform float coverage; // @param 0..1 = 0.55 "How much of the sphere the noise fills"
uniform vec3 sun_dir; // @param = 0.5, 0.8, 0.3 "Direction toward the sun"
uniform float sun_intensity; // @param 0..40 = 10 "Sun irradiance"
uniform int view_steps; // @param 8..256 = 64 "Samples along the view ray"
uniform int light_steps; // @param 1..32 = 6 "Samples toward the sun"

float density(vec3 p) {
    float n = texture(noise, p * 0.45 + vec3(0.05, 0.0, 0.03) * iTime).r;
    float falloff = saturate(1.0 - length(p));                     // inside the unit sphere
    return saturate((n - (1.0 - coverage)) * 4.0) * smoothstep(0.0, 0.35, falloff);
}

vec3 cameraRay(vec2 fragCoord) {
    vec2 ndc = fragCoord / iResolution.xy * 2.0 - 1.0;
    vec4 nearPoint = uInvViewProjection * vec4(ndc, -1.0, 1.0);
    vec4 farPoint = uInvViewProjection * vec4(ndc, 1.0, 1.0);
    return normalize(farPoint.xyz / farPoint.w - nearPoint.xyz / nearPoint.w);
}

// Linear radiance to the screen: an exponential tone curve, then gamma.
vec3 display(vec3 radiance) { return pow(1.0 - exp(-1.6 * radiance), vec3(1.0 / 2.2)); }

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec3 ro = uCameraPos, rd = cameraRay(fragCoord), sun = normalize(sun_dir);
    vec3 background = mix(vec3(0.55, 0.65, 0.8), vec3(0.15, 0.3, 0.6), saturate(rd.y * 2.0 + 0.5));
    // the part of the ray inside the unit sphere
    float b = dot(ro, rd), c = dot(ro, ro) - 1.0, h = b * b - c;
    if (h <= 0.0) { fragColor = vec4(display(background), 1.0); return; }
    float t0 = max(-b - sqrt(h), 0.0), t1 = -b + sqrt(h);
    float dt = (t1 - t0) / float(view_steps);
    float transmittance = 1.0;
    vec3 light = vec3(0.0);
    float phase = phaseHG(dot(rd, sun), g);
    for (int i = 0; i < view_steps; i++) {
        vec3 p = ro + rd * (t0 + (float(i) + 0.5) * dt);
        float sigma = sigma_t * density(p);
        if (sigma <= 0.0) continue;
        float optical = 0.0, ldt = 1.0 / float(light_steps);
        for (int j = 0; j < light_steps; j++) optical += sigma_t * density(p + sun * (float(j) + 0.5) * ldt) * ldt;
        vec3 inscatter = vec3(sun_intensity) * phase * albedo * exp(-optical) + 0.15 * background * albedo;
        float stepT = exp(-sigma * dt);
        light += transmittance * inscatter * (1.0 - stepT);   // exact over a step of constant density
        transmittance *= stepT;
        if (transmittance < 1e-3) break;
    }
    fragColor = vec4(display(light + transmittance * background), 1.0);
}
"""

TEMPLATES: dict[str, dict[str, str]] = {
    "fullscreen": {"@NAME@.toml": _FULLSCREEN_TOML, "@NAME@.glsl": _FULLSCREEN_GLSL},
    "feedback": {"@NAME@.toml": _FEEDBACK_TOML, "trail.glsl": _FEEDBACK_TRAIL, "show.glsl": _FEEDBACK_SHOW},
    "raymarch": {"@NAME@.toml": _RAYMARCH_TOML, "@NAME@.glsl": _RAYMARCH_GLSL},
    "volume": {"@NAME@.toml": _VOLUME_TOML, "bake.comp.glsl": _VOLUME_BAKE, "march.glsl": _VOLUME_MARCH},
}


def new_scene(folder: str | Path, template: str = "fullscreen") -> Path:
    """Write a scene folder from a template; return the scene file. The folder's name names the scene."""
    if template not in TEMPLATES:
        raise UsageError(f"unknown template '{template}'; expected one of: {', '.join(TEMPLATES)}")
    folder = Path(folder)
    name = folder.name
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", name):
        raise UsageError(f"'{name}': a scene name is letters, digits, '_' and '-', starting with a letter or '_'")
    from ..base.paths import scenes_dir

    if (scenes_dir() / f"{name}.toml").is_file():
        raise UsageError(
            f"'{name}' is the name of a shipped scene (`shaderlab render {name}` opens that one, not a folder "
            f"of that name); nothing was written: choose another name, such as 'my_{name}'"
        )
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        raise UsageError(f"{folder} already exists; nothing was written (choose another name or remove it)")
    from ..base.files import atomic_write

    folder.mkdir(parents=True, exist_ok=True)
    scene_file = folder / f"{name}.toml"
    for file_name, text in TEMPLATES[template].items():
        content = text.replace("@NAME@", name)

        def write(tmp: Path, text: str = content) -> None:
            Path(tmp).write_text(text)

        atomic_write(folder / file_name.replace("@NAME@", name), write)
    return scene_file
