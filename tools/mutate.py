"""Mutation run: plant one small deliberate bug at a time and check that a test fails.

Each mutation is (id, file, exact original text, replacement, tests that cover it). The tool copies
the project into a scratch folder (never touching the working tree), checks that every original
text occurs exactly once (a stale mutation, whose text moved or changed, is an error listed before
anything runs), runs the mapped tests unmutated once (they must pass), then for each mutation writes
the mutated file, runs its tests and restores the file. A mutation is killed when its tests fail
(or hang past --timeout). It prints a table and the kill rate; docs/testing.md explains the
survivors that are equivalent mutations.

    python tools/mutate.py                 # every mutation (about 6 minutes on 2 cores)
    python tools/mutate.py --list          # the table of mutations, without running
    python tools/mutate.py --only powder-doubled darkness-ignored
    python tools/mutate.py --match relief  # ids or files containing the text
    python tools/mutate.py --json out.json

Not part of CI (too slow; tests/project/test_mutate_table.py checks only that the table is not stale).
Tests run with this interpreter, or the project's .venv when this one lacks the test dependencies
(so `python tools/mutate.py` works after bash tools/setup.sh test), with the scratch copy first on
PYTHONPATH so that its `shaderlab` is the one imported, under xvfb-run when there is no display.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutation:
    id: str
    file: str
    original: str
    replacement: str
    tests: tuple[str, ...]


def M(id, file, original, replacement, *tests):  # noqa: N802 - a table constructor
    return Mutation(id, file, original, replacement, tuple(tests))


SDF = "tests/techniques/test_sdf.py"
VOL = "tests/techniques/test_volumetric.py"
TERMS = "tests/techniques/test_march_terms.py"
SEA = "tests/techniques/test_cloudsea.py"
PERF = "tests/techniques/test_volumetric_perf.py"
GAPS = "tests/project/test_mutation_gaps.py"
PROD = "tests/outputs/test_production.py"
AUDIO = "tests/lab/test_audio.py"

MUTATIONS: list[Mutation] = [
    # ---------------------------------------------------------------- glsl/lib/sdf.glsl
    M(
        "sdf-sphere-radius",
        "glsl/lib/sdf.glsl",
        "return length(p) - radius;",
        "return length(p) - 0.9 * radius;",
        SDF + "::test_distance_functions_match_numpy",
    ),
    M(
        "sdf-box-interior",
        "glsl/lib/sdf.glsl",
        "min(max(q.x, max(q.y, q.z)), 0.0);",
        "min(max(q.x, max(q.y, q.z)), 0.0) * 0.5;",
        SDF + "::test_distance_functions_match_numpy",
    ),
    M(
        "sdf-torus-plane",
        "glsl/lib/sdf.glsl",
        "vec2 q = vec2(length(p.xz) - radii.x, p.y);",
        "vec2 q = vec2(length(p.xy) - radii.x, p.z);",
        SDF + "::test_distance_functions_match_numpy",
    ),
    M(
        "csg-subtraction-sign",
        "glsl/lib/sdf.glsl",
        "return max(distBase, -distCut);",
        "return max(distBase, distCut);",
        SDF + "::test_csg_operators",
    ),
    M(
        "smin-poly-h-sign",
        "glsl/lib/sdf.glsl",
        "float h = clamp(0.5 + 0.5 * (b - a) / k, 0.0, 1.0);",
        "float h = clamp(0.5 + 0.5 * (a - b) / k, 0.0, 1.0);",
        SDF + "::test_smin_matches_numpy_inside_the_blend",
        SDF + "::test_smin_dip_at_equal_arguments",
    ),
    M(
        "smin-poly-paper-eq3",
        "glsl/lib/sdf.glsl",
        "return mix(b, a, h) - k * h * (1.0 - h);",
        "return a + (1.0 - h) * b - k * h * (1.0 - h);",
        SDF + "::test_smin_matches_numpy_inside_the_blend",
        SDF + "::test_smin_dip_at_equal_arguments",
    ),
    M(
        "smin-cubic-dip",
        "glsl/lib/sdf.glsl",
        "return min(a, b) - h * h * h * k * (1.0 / 6.0);",
        "return min(a, b) - h * h * h * k * (1.0 / 4.0);",
        SDF + "::test_smin_matches_numpy_inside_the_blend",
        SDF + "::test_smin_dip_at_equal_arguments",
    ),
    M(
        "smin-exp-natural-log",
        "glsl/lib/sdf.glsl",
        "return m - k * log2(exp2((m - a) / k) + exp2((m - b) / k));",
        "return m - k * log(exp((m - a) / k) + exp((m - b) / k));",
        SDF + "::test_smin_matches_numpy_inside_the_blend",
        SDF + "::test_smin_dip_at_equal_arguments",
    ),
    # ---------------------------------------------------------------- glsl/lib/raymarch.glsl
    M(
        "trace-overstep",
        "glsl/lib/raymarch.glsl",
        "rayDist += dist;",
        "rayDist += 1.6 * dist;",
        SDF + "::test_sphere_trace_covers_the_analytic_projection",
        SDF + "::test_reference_images",
    ),
    M(
        "soft-shadow-classic",
        "glsl/lib/raymarch.glsl",
        "shade = min(shade, hardness * closest / max(t - y, 1e-4));",
        "shade = min(shade, hardness * dist / t);",
        SDF + "::test_soft_shadow_against_the_penumbra_of_a_sphere",
    ),
    M(
        "normal-tetra-offset",
        "glsl/lib/raymarch.glsl",
        "k.xxx * sceneSDF(p + k.xxx * h));",
        "k.xxx * sceneSDF(p + k.xxx * h * 3.0));",
        SDF + "::test_reference_images",
    ),
    M(
        "rim-light-signed",
        "glsl/lib/raymarch.glsl",
        "float facing = abs(dot(normal, rd));",
        "float facing = dot(normal, rd);",
        SDF + "::test_reference_images",
    ),
    # ---------------------------------------------------------------- glsl/lib/phase.glsl
    M(
        "phase-pi",
        "glsl/lib/phase.glsl",
        "const float PHASE_PI = 3.14159265358979;",
        "const float PHASE_PI = 3.15;",
        VOL + "::test_hg_phase_integrates_to_one_and_mean_cosine_is_g",
    ),
    M(
        "hg-g-sign",
        "glsl/lib/phase.glsl",
        "float denom = 1.0 + g2 - 2.0 * g * cos_theta;",
        "float denom = 1.0 + g2 + 2.0 * g * cos_theta;",
        VOL + "::test_hg_phase_integrates_to_one_and_mean_cosine_is_g",
    ),
    M(
        "dual-lobe-weight",
        "glsl/lib/phase.glsl",
        "phaseHG(cos_theta, g_back), back_weight);",
        "phaseHG(cos_theta, g_back), 1.0 - back_weight);",
        VOL + "::test_hg_phase_integrates_to_one_and_mean_cosine_is_g",
    ),
    # ---------------------------------------------------------------- glsl/lib/volume.glsl
    M(
        "coverage-eq18",
        "glsl/lib/volume.glsl",
        "saturate(global_coverage - 0.5) * w_c1 * 2.0);",
        "saturate(global_coverage - 0.5) * w_c1 * 1.0);",
        VOL + "::test_density_terms_match_the_paper_equations",
    ),
    M(
        "shape-round-bottom",
        "glsl/lib/volume.glsl",
        "remap(height_fraction, 0.0, 0.07, 0.0, 1.0)",
        "remap(height_fraction, 0.0, 0.1, 0.0, 1.0)",
        TERMS + "::test_density_with_and_without_detail",
    ),
    M(
        "height-profile",
        "glsl/lib/volume.glsl",
        "mix(0.3, 1.0, height_fraction)",
        "mix(0.4, 1.0, height_fraction)",
        TERMS + "::test_density_with_and_without_detail",
    ),
    M(
        "powder-doubled",
        "glsl/lib/volume.glsl",
        "return 1.0 - exp(-2.0 * optical_depth);",
        "return 2.0 * (1.0 - exp(-2.0 * optical_depth));",
        TERMS + "::test_in_scattered_light",
    ),
    M(
        "analytic-step-no-transmittance",
        "glsl/lib/volume.glsl",
        "radiance += transmittance * source * albedo * (1.0 - step_transmittance);",
        "radiance += source * albedo * (1.0 - step_transmittance);",
        VOL + "::test_slab_single_scattering_unattenuated_sun",
    ),
    M(
        "integrator-select",
        "glsl/lib/volume.glsl",
        "if (integrator == 1) integrateStepPaper",
        "if (integrator != 1) integrateStepPaper",
        VOL + "::test_paper_integrator_needs_many_steps_analytic_does_not",
    ),
    M(
        "box-exit",
        "glsl/lib/volume.glsl",
        "t_exit = min(min(tmax.x, tmax.y), tmax.z);",
        "t_exit = min(tmax.x, tmax.y);",
        VOL + "::test_homogeneous_box_transmittance_is_beer_lambert",
    ),
    # ---------------------------------------------------------------- glsl/volumetric/march.glsl
    M(
        "darkness-ignored",
        "glsl/volumetric/march.glsl",
        "float sun_transmittance = saturate((beer(light_depth) - darkness_threshold) / (1.0 - darkness_threshold));",
        "float sun_transmittance = beer(light_depth);",
        TERMS + "::test_in_scattered_light",
    ),
    M(
        "powder-argument-doubled",
        "glsl/volumetric/march.glsl",
        "powder(2.0 * light_depth",
        "powder(4.0 * light_depth",
        TERMS + "::test_in_scattered_light",
    ),
    M(
        "powder-no-view-fade",
        "glsl/volumetric/march.glsl",
        "sigma * 0.05), 0.5 - 0.5 * cos_theta);",
        "sigma * 0.05), 1.0);",
        TERMS + "::test_in_scattered_light",
    ),
    M(
        "ambient-no-height",
        "glsl/volumetric/march.glsl",
        "vec3 ambient = ambient_strength * mix(sky_horizon * 0.25, sky_zenith, heightFraction(p.y));",
        "vec3 ambient = ambient_strength * sky_zenith;",
        TERMS + "::test_in_scattered_light",
    ),
    M(
        "perlin-worley-channel",
        "glsl/volumetric/march.glsl",
        "float base_shape = remap(s.r,",
        "float base_shape = remap(s.g,",
        TERMS + "::test_density_with_and_without_detail",
    ),
    M(
        "light-march-endpoint",
        "glsl/volumetric/march.glsl",
        "sun * ((float(i) + 0.5) * dt), LIGHT_MARCH_DETAIL) * dt;",
        "sun * ((float(i) + 1.0) * dt), LIGHT_MARCH_DETAIL) * dt;",
        TERMS + "::test_light_optical_depth",
    ),
    M(
        "fast-light-early-exit",
        "glsl/volumetric/march.glsl",
        "if (depth * extinction * light_absorption > opaque_depth) break;",
        "if (depth * extinction * light_absorption > 1.0) break;",
        TERMS + "::test_light_optical_depth",
    ),
    M(
        "wind-shear",
        "glsl/volumetric/march.glsl",
        "(h * 0.5 / max(length(wind), 1e-3))",
        "(h * 0.25 / max(length(wind), 1e-3))",
        TERMS + "::test_density_with_and_without_detail",
    ),
    M(
        "detail-erosion-edges",
        "glsl/volumetric/march.glsl",
        "mix(detail_fbm, 1.0 - detail_fbm, saturate(h * 5.0))",
        "mix(1.0 - detail_fbm, detail_fbm, saturate(h * 5.0))",
        TERMS + "::test_density_with_and_without_detail",
    ),
    M(
        "fast-min-transmittance",
        "glsl/volumetric/march.glsl",
        "#define FAST_MIN_TRANSMITTANCE 0.01",
        "#define FAST_MIN_TRANSMITTANCE 0.3",
        VOL + "::test_reference_images",
    ),
    M(
        "sun-disc",
        "glsl/volumetric/sun_disc.glsl",
        "step(0.99996, dot(rd, sun)) * 2.0",
        "step(0.99996, dot(rd, sun)) * 0.5",
        VOL + "::test_reference_images",
    ),
    M(
        "span-first-is-last",
        "glsl/volumetric/march.glsl",
        "span = vec2(min(span.x, t), t);",
        "span = vec2(t, t);",
        PERF + "::test_span_pass_skips_only_empty_space",
    ),
    M(
        "sun-depth-grid-ignores-wind",
        "glsl/volumetric/march.glsl",
        "    centre -= windOffset().xz;",
        "",
        PERF + "::test_baked_light_stands_in_for_the_light_march",
    ),
    M(
        "sun-depth-unwarped-bake",
        "glsl/volumetric/sun_depth.comp.glsl",
        "sunDepthUnwarp(2.0 * (vec2(texel.xy) + 0.5) / vec2(uImageSize.xy) - 1.0)",
        "(2.0 * (vec2(texel.xy) + 0.5) / vec2(uImageSize.xy) - 1.0)",
        PERF + "::test_baked_light_stands_in_for_the_light_march",
    ),
    M(
        "sun-depth-level-off-by-one",
        "glsl/volumetric/sun_depth.comp.glsl",
        "float(texel.z) / float(max(levels - 1, 1))",
        "float(texel.z) / float(levels)",
        PERF + "::test_baked_light_stands_in_for_the_light_march",
    ),
    M(
        "camera-moved-never-due",
        "shaderlab/gl/bakes.py",
        "and math.dist(position, last) >= moved",
        "and math.dist(position, last) >= moved * 1e9",
        "tests/lab/test_rebake_every.py",
    ),
    M(
        "every-never-due",
        "shaderlab/gl/bakes.py",
        "if every is not None and abs(time - self.time.get(key, time)) >= every:",
        "if False:",
        "tests/lab/test_rebake_every.py",
    ),
    M(
        "resolve-erases-sun-disc",
        "glsl/volumetric/resolve.frag.glsl",
        "high += sun_color * sun_intensity * analyticSunDisc(",
        "high += 0.0 * sun_color * sun_intensity * analyticSunDisc(",
        PERF + "::test_temporal_keeps_the_sun_disc",
    ),
    M(
        "tonemap-upsample-snaps",
        "glsl/volumetric/tonemap.frag.glsl",
        "textureLod(radiance, gl_FragCoord.xy / iResolution.xy, 0.0)",
        "textureLod(radiance, floor(gl_FragCoord.xy * 0.5) * 2.0 / iResolution.xy, 0.0)",
        PERF + "::test_half_resolution_history_is_upsampled_by_the_tone_map",
    ),
    # ---------------------------------------------------------------- glsl/lib/relief.glsl
    M(
        "relief-shadow-always-lit",
        "glsl/lib/relief.glsl",
        "return 1.0 - clamp(occlusion * softness, 0.0, 1.0);",
        "return 1.0;",
        "tests/techniques/test_relief_shadow.py",
    ),
    M(
        "relief-shadow-direction",
        "glsl/lib/relief.glsl",
        "vec2 toward_light = light_ts.xy / light_ts.z * depth_uv;",
        "vec2 toward_light = -light_ts.xy / light_ts.z * depth_uv;",
        "tests/techniques/test_relief_shadow.py",
    ),
    M(
        "relief-parallax-direction",
        "glsl/lib/relief.glsl",
        "vec2 parallax = -view_ts.xy / max(view_ts.z, 1e-3)",
        "vec2 parallax = view_ts.xy / max(view_ts.z, 1e-3)",
        SEA + "::test_constant_depth_offset_equals_analytic_parallax",
    ),
    M(
        "relief-hit-depth",
        "glsl/lib/relief.glsl",
        "hit_depth = 0.5 * (above + below);",
        "hit_depth = below;",
        SEA + "::test_constant_depth_offset_equals_analytic_parallax",
    ),
    # ---------------------------------------------------------------- glsl/lib/gradient_noise.glsl
    M(
        "noise-fade-cubic",
        "glsl/lib/gradient_noise.glsl",
        "fp = fp * fp * fp * (fp * (fp * 6.0 - 15.0) + 10.0);",
        "fp = fp * fp * (3.0 - 2.0 * fp);",
        SEA + "::test_gradient_noise_glsl_equals_numpy",
    ),
    M(
        "noise-hash-41",
        "glsl/lib/gradient_noise.glsl",
        "x = fract(x / 41.0) * 2.0 - 1.0;",
        "x = fract(x / 43.0) * 2.0 - 1.0;",
        SEA + "::test_gradient_noise_glsl_equals_numpy",
    ),
    M(
        "noise-octave-gain",
        "glsl/lib/gradient_noise.glsl",
        "weight *= gain;",
        "weight *= gain * gain;",
        SEA + "::test_height_map_pass_equals_numpy",
    ),
    # ---------------------------------------------------------------- glsl/lib/worley.glsl
    M(
        "worley-neighbourhood",
        "glsl/lib/worley.glsl",
        "for (int z = -1; z <= 1; ++z)",
        "for (int z = 0; z <= 1; ++z)",
        VOL + "::test_worley_detail_channels_match_brute_force",
    ),
    M(
        "worley-octave-salt",
        "glsl/lib/worley.glsl",
        "0.25 * worleyInverted(p, 2 * cells, salt + 1u)",
        "0.25 * worleyInverted(p, 2 * cells, salt + 2u)",
        VOL + "::test_worley_detail_channels_match_brute_force",
    ),
    M(
        "worley-no-wrap",
        "glsl/lib/worley.glsl",
        "ivec3 c = wrapCell(cell, cells);\n    uint index",
        "ivec3 c = cell;\n    uint index",
        VOL + "::test_worley_tiles_across_faces",
    ),
    M(
        "perlin-linear-fade",
        "glsl/lib/worley.glsl",
        "vec3 u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);",
        "vec3 u = f;",
        TERMS + "::test_shape_noise_red_channel_is_perlin_worley",
    ),
    M(
        "perlin-worley-remap",
        "glsl/lib/worley.glsl",
        "remap(perlin01, -worley01, 1.0, 0.0, 1.0)",
        "remap(perlin01, worley01 - 1.0, 1.0, 0.0, 1.0)",
        TERMS + "::test_shape_noise_red_channel_is_perlin_worley",
    ),
    # ---------------------------------------------------------------- temporal: clouds and phantom history
    M(
        "bayer-order",
        "glsl/volumetric/temporal.glsl",
        "ivec2(0, 0), ivec2(2, 2), ivec2(2, 0)",
        "ivec2(0, 0), ivec2(2, 0), ivec2(2, 0)",
        GAPS + "::test_temporal_march_order_covers_every_block_pixel_and_each_quarter_every_4_frames",
    ),
    M(
        "reprojection-no-divide",
        "glsl/volumetric/temporal.glsl",
        "return clip.xy / clip.w * 0.5 + 0.5;",
        "return clip.xy * 0.5 + 0.5;",
        PERF + "::test_temporal_follows_the_wind",
    ),
    M(
        "phantom-weights",
        "glsl/sdf/phantom_blend.frag.glsl",
        "float weight = 1.0 / float(i);",
        "float weight = 1.0 / float(i * i);",
        SDF + "::test_moving_scene_blends_the_last_n_frames_with_weights_1_over_i",
    ),
    M(
        "phantom-ema-swapped",
        "glsl/sdf/phantom_ema.frag.glsl",
        "mix(now, previous, ema_decay)",
        "mix(previous, now, ema_decay)",
        SDF + "::test_moving_scene_exponential_average",
    ),
    # ---------------------------------------------------------------- renderer (planner + executor after the refactor)
    M(
        "executor-drop-last-good",
        "shaderlab/gl/executor.py",
        "prog = self._programs.get(p.index)\n                    if prog is not None and prog.identity",
        "prog = None\n                    if prog is not None and prog.identity",
        "tests/lab/test_reload.py::test_watch_command_rewrites_image_on_save",
    ),
    M(
        "executor-no-swap",
        "shaderlab/gl/executor.py",
        "            for w in p.spec.writes:\n                self._targets[w].swap()\n        if self.time_passes:",
        "        if self.time_passes:",
        "tests/gl/test_render.py::test_ping_pong_accumulates",
    ),
    M(
        "executor-no-clear",
        "shaderlab/gl/executor.py",
        "clear = DEFAULT_CLEAR if key not in cleared else False",
        "clear = False",
        "tests/gl/test_render.py::test_mesh_pass_covers_analytic_footprint",
        GAPS + "::test_a_mesh_pass_clears_its_target_every_frame",
    ),
    M(
        "executor-iresolution",
        "shaderlab/gl/passes.py",
        'values["iResolution"] = (float(size[0]), float(size[1]),',
        'values["iResolution"] = (float(size[0]), float(size[0]),',
        "tests/gl/test_render.py::test_shadertoy_file_matches_numpy",
    ),
    M(
        "executor-read-flip",
        "shaderlab/gl/readback.py",
        ".reshape(h, w, comps)[::-1]",
        ".reshape(h, w, comps)",
        "tests/gl/test_render.py::test_shadertoy_file_matches_numpy",
    ),
    M(
        "executor-work-groups",
        "shaderlab/gl/executor.py",
        "                -(-int(n) // int(local))\n",
        "                (int(n) // int(local))\n",
        "tests/gl/test_render.py::test_compute_writes_3d_texture",
        "tests/techniques/test_cloudsea.py::test_height_map_pass_equals_numpy",
    ),
    M(
        "fragment-kernel-no-discard",
        "shaderlab/planning/plan.py",
        '            "    if (!shaderlab_stored) discard;",\n',
        '            "    if (!shaderlab_stored) { shaderlab_value = vec4(0.0); }",\n',
        "tests/gl/test_gl_versions.py::test_a_fragment_kernel_that_skips_texels_leaves_them_as_they_were",
    ),
    M(
        "fragment-kernel-slab-not-preserved",
        "shaderlab/gl/passes.py",
        "    back.read_into(slab.volume)\n",
        "    pass\n",
        "tests/gl/test_gl_versions.py::test_a_fragment_kernel_that_skips_texels_leaves_them_as_they_were",
    ),
    M(
        "fragment-kernel-slice-base",
        "shaderlab/gl/passes.py",
        "            base.value = first\n",
        "            base.value = 0\n",
        "tests/gl/test_gl_versions.py::test_a_fragment_kernel_that_skips_texels_leaves_them_as_they_were",
    ),
    M(
        "fragment-kernel-scattered-writes-allowed",
        "shaderlab/planning/plan.py",
        "        if not (coord in own or _OWN_TEXEL_EXPR.match(coord)):\n",
        "        if False:\n",
        "tests/base/test_platform.py::test_which_kernels_can_run_as_fragment_shaders",
    ),
    M(
        "uniform-layouts-kept-below-430",
        "shaderlab/planning/plan.py",
        "        if version < needs:\n",
        "        if False:\n",
        "tests/base/test_platform.py::test_explicit_uniform_locations_and_sampler_bindings_are_dropped_where_glsl_lacks_them",
    ),
    M(
        "glsl-version-ignores-context",
        "shaderlab/planning/plan.py",
        "    return gl_version if gl_version >= 400 else 330\n",
        "    return 430\n",
        "tests/base/test_platform.py::test_glsl_version_follows_the_context",
    ),
    M(
        "planner-all-params",
        "shaderlab/planning/plan.py",
        "        if name in words:  # only what the program mentions",
        "        if True:  # only what the program mentions",
        "tests/planning/test_plan.py::test_a_program_gets_only_the_parameters_it_mentions",
    ),
    M(
        "lab-frame-time",
        "shaderlab/lab/inputs.py",
        "t = start + index / fps",
        "t = start + (index + 1) / fps",
        "tests/gl/test_render.py::test_shadertoy_file_matches_numpy",
        GAPS + "::test_frame_i_is_at_time_start_plus_i_over_fps",
    ),
    M(
        "lab-unchecked-params",
        "shaderlab/lab/lab.py",
        "self._overrides[name] = self.scene.check_param(name, value)",
        "self._overrides[name] = value",
        "tests/lab/test_api.py::test_misspelt_parameter_fails_with_did_you_mean",
    ),
    # ---------------------------------------------------------------- notebook view (_view.py)
    M(
        "view-two-in-flight",
        "shaderlab/notebook/viewer.py",
        "or not self.canvas._has_visible_views or self.in_flight() > 0:",
        "or not self.canvas._has_visible_views or self.in_flight() > 1:",
        "tests/notebook/test_notebook_view.py::test_one_frame_in_flight_drops_intermediate_changes",
    ),
    M(
        "view-gl-off-thread",
        "shaderlab/notebook/viewer.py",
        "        if self._loop is None or threading.get_ident() == self._thread:",
        "        if True:",
        "tests/notebook/test_notebook_view.py::test_widget_messages_from_another_thread_run_on_the_view_thread",
    ),
    M(
        "view-release-drops-position",
        "shaderlab/notebook/viewer.py",
        '            if self.pointer.pressed and "x" in event:',
        "            if False:",
        "tests/notebook/test_notebook_view.py::test_drag_sets_imouse_in_render_pixels",
    ),
    # ---------------------------------------------------------------- GLSL preprocessor
    M(
        "glsl-line-off-by-one",
        "shaderlab/source/assemble.py",
        'out.append(f"#line {sid * LINE_STRIDE + number + 1} {sid}")',
        'out.append(f"#line {sid * LINE_STRIDE + number} {sid}")',
        "tests/source/test_glsl.py",
    ),
    M(
        "glsl-include-twice",
        "shaderlab/source/assemble.py",
        "                if target not in files:\n                    visit(target)",
        "                visit(target)",
        "tests/source/test_glsl.py::test_each_file_included_once",
    ),
    M(
        "glsl-no-cycle-check",
        "shaderlab/source/assemble.py",
        "if target in stack:",
        "if False:",
        "tests/source/test_glsl.py::test_cycle_is_an_error_with_the_chain",
    ),
    # ---------------------------------------------------------------- watcher
    M(
        "watch-mtime-only",
        "shaderlab/base/watch.py",
        "            if new_digest != digest:\n                changed.add(path)",
        "            changed.add(path)",
        "tests/lab/test_reload.py::test_watcher_compares_content",
    ),
    M(
        "watch-truncated-file",
        "shaderlab/base/watch.py",
        "            if new_sig[1] == 0:\n                continue",
        "",
        "tests/lab/test_reload.py::test_watcher_waits_for_content_after_truncation",
    ),
    # ---------------------------------------------------------------- outputs
    M(
        "output-not-atomic",
        "shaderlab/base/files.py",
        "        write(Path(tmp))\n",
        "        write(path)\n",
        "tests/outputs/test_output.py",
        "tests/cli/test_cli.py::test_failed_render_keeps_existing_output",
    ),
    M(
        "png-filter",
        "shaderlab/outputs/files.py",
        "np.subtract(data[:, bpp:], data[:, :-bpp], out=raw[:, bpp + 1 :])",
        "np.add(data[:, bpp:], data[:, :-bpp], out=raw[:, bpp + 1 :])",
        "tests/outputs/test_output.py::test_fast_png_decodes_to_the_same_pixels",
    ),
    # ---------------------------------------------------------------- production renders
    M(
        "ssaa-not-n-rooks",
        "shaderlab/lab/multisample.py",
        "(n * j + (n - 1 - i) + 0.5) / (n * n) - 0.5",
        "(n * j + 0.5) / (n * n) - 0.5",
        PROD + "::test_sample_pattern_is_stratified_and_n_rooks",
    ),
    M(
        "ssaa-average-encoded",
        "shaderlab/gl/readback.py",
        "c.rgb = mix(c.rgb / 12.92, pow((c.rgb + 0.055) / 1.055, vec3(2.4)), greaterThan(c.rgb, vec3(0.04045)));",
        "c.rgb = c.rgb;",
        PROD + "::test_ssaa_averages_in_linear_light",
    ),
    M(
        "fragcoord-offset-dropped",
        "shaderlab/planning/plan.py",
        '#define {FRAGCOORD} (gl_FragCoord + vec4(uFragCoordOffset, 0.0, 0.0))"',
        '#define {FRAGCOORD} (gl_FragCoord)"',
        PROD + "::test_ssaa_edges_match_a_16x_render_filtered_down",
        PROD + "::test_tiled_shadertoy_file_sees_the_full_resolution",
    ),
    M(
        "tile-projection-sign",
        "shaderlab/gl/passes.py",
        "b = (a[0] - 1.0 - 2.0 * offset[0] / size[0], a[1] - 1.0 - 2.0 * offset[1] / size[1])",
        "b = (a[0] - 1.0 + 2.0 * offset[0] / size[0], a[1] - 1.0 - 2.0 * offset[1] / size[1])",
        PROD + "::test_tiled_equals_untiled",
        PROD + "::test_ssaa_jitters_mesh_passes_through_the_projection",
    ),
    M(
        "shutter-not-midpoints",
        "shaderlab/lab/multisample.py",
        "shutter_seconds * (k + 0.5) / samples",
        "shutter_seconds * k / samples",
        PROD + "::test_motion_blur_is_the_average_of_renders_at_the_sample_times",
    ),
    M(
        "keys-smooth-is-linear",
        "shaderlab/scene/keys.py",
        'w = u * u * (3.0 - 2.0 * u) if mode == "smooth" else u',
        "w = u",
        PROD + "::test_keyed_parameters_follow_their_curves",
    ),
    M(
        "png16-scale",
        "shaderlab/outputs/video.py",
        "top = 65535.0 if self.bit_depth == 16 else 255.0",
        "top = 65280.0 if self.bit_depth == 16 else 255.0",
        PROD + "::test_png_16_bit_keeps_what_8_bits_round_away",
    ),
    M(
        "png-no-srgb-chunk",
        "shaderlab/outputs/files.py",
        "    if srgb:  # sRGB, rendering intent perceptual",
        "    if False:  # sRGB, rendering intent perceptual",
        PROD + "::test_poster_png_is_streamed_band_by_band_and_equals_the_untiled_render",
    ),
    M(
        "audio-smoothing-0.8",
        "shaderlab/lab/audio.py",
        "SMOOTHING = 0.5",
        "SMOOTHING = 0.8",
        AUDIO + "::test_the_spectrum_rises_at_an_onset_as_the_analyser_smooths_it",
    ),
    M(
        "audio-db-floor",
        "shaderlab/lab/audio.py",
        "MIN_DB, MAX_DB = -100.0, -30.0",
        "MIN_DB, MAX_DB = -90.0, -30.0",
        AUDIO + "::test_a_440_hz_sine_lights_its_bin",
    ),
    # ---------------------------------------------------------------- CLI
    M(
        "timeout-python-timer",
        "shaderlab/cli/main.py",
        "    faulthandler.dump_traceback_later(seconds, exit=True, file=_timeout_pipe)",
        '    __import__("threading").Timer(seconds, lambda: (_timeout_pipe.write("x"), _timeout_pipe.flush(), '
        "os._exit(1))).start()",
        "tests/gl/test_reliability.py::test_timeout_ends_a_render_blocked_in_the_driver",
    ),
    M(
        "cli-size-zero",
        "shaderlab/cli/options.py",
        "if w <= 0 or h <= 0:",
        "if w < 0 or h < 0:",
        "tests/cli/test_cli.py::test_usage_errors",
        "tests/cli/test_bad_inputs.py",
    ),
    M(
        "cli-exit-code",
        "shaderlab/cli/main.py",
        "        return err.exit_code\n",
        "        return 1\n",
        "tests/cli/test_cli.py::test_usage_errors",
    ),
    # ---------------------------------------------------------------- scene loader
    M(
        "scene-unknown-key",
        "shaderlab/scene/table.py",
        "                if key not in allowed:\n",
        "                if key not in allowed and False:\n",
        "tests/scene/test_scene.py",
        "tests/cli/test_bad_inputs.py",
    ),
    # ---------------------------------------------------------------- teaching: annotations, compare
    M(
        "annotation-range-unchecked",
        "shaderlab/scene/annotations.py",
        "        if rng[0] > rng[1]:\n",
        "        if rng[0] > rng[1] and False:\n",
        "tests/scene/test_annotations.py::test_a_malformed_annotation_names_file_and_line",
    ),
    M(
        "annotation-no-broadcast",
        "shaderlab/scene/annotations.py",
        "        numbers = numbers * n  # vec3(0.5)\n",
        "        numbers = numbers + [0.0] * (n - 1)\n",
        "tests/scene/test_annotations.py::test_what_else_a_user_writes",
    ),
    M(
        "annotation-toml-loses",
        "shaderlab/scene/toml.py",
        "        params.setdefault(name, param)\n",
        "        params[name] = param\n",
        "tests/scene/test_annotations.py::test_a_scene_file_reads_its_programs_annotations_and_wins",
    ),
    M(
        "ssim-k2",
        "shaderlab/apps/compare.py",
        "(0.03 * data_range) ** 2",
        "(0.3 * data_range) ** 2",
        "tests/apps/test_compare.py::test_against_scikit_image",
    ),
    M(
        "ssim-sample-covariance",
        "shaderlab/apps/compare.py",
        "    sxy = _filter_valid(x * y, g) - mx * my\n",
        "    sxy = (_filter_valid(x * y, g) - mx * my) * 121.0 / 120.0\n",
        "tests/apps/test_compare.py::test_against_scikit_image",
    ),
    M(
        "psnr-amplitude",
        "shaderlab/apps/compare.py",
        "10.0 * math.log10(data_range**2 / mse)",
        "20.0 * math.log10(data_range**2 / mse)",
        "tests/apps/test_compare.py::test_psnr_of_a_constant_offset_is_20_log10_of_peak_over_offset",
    ),
    M(
        "compare-size-of-b",
        "shaderlab/apps/compare.py",
        "            size, fps = lab.size, lab.fps\n",
        "            fps = lab.fps\n",
        "tests/apps/test_compare.py::test_compare_renders_both_with_the_same_options",
    ),
    # ---------------------------------------------------------------- the live window as an instrument
    M(
        "gif-delay-uncapped",
        "shaderlab/outputs/files.py",
        "step = max(1000.0 / fps, GIF_MIN_DELAY_MS)",
        "step = 1000.0 / fps",
        "tests/lab/test_session.py::test_gif_delays_follow_the_clip_clock_in_centiseconds",
        "tests/cli/test_rough_edges.py::test_gif_delays_are_at_least_20_ms_and_say_so",
    ),
    M(
        "half-float-texture-bytes",
        "shaderlab/scene/textures.py",
        '        data = data.astype("f2")',
        "        pass",
        "tests/cli/test_rough_edges.py::test_a_png_loads_into_a_half_float_ping_pong_target",
    ),
    M(
        "reset-keeps-buffers",
        "shaderlab/gl/executor.py",
        "written = {w for p in self.plan.passes if not p.once for w in p.spec.writes}",
        "written: set[str] = set()",
        "tests/live/test_live_tools.py::test_b_resets_the_feedback_buffers_and_r_the_time",
        "tests/cli/test_rough_edges.py::test_watch_restarts_feedback_on_every_render",
    ),
    M(
        "replay-mouse-unscaled",
        "shaderlab/lab/session.py",
        "mouse = (mx * w, my * h, cx * w, cy * h)",
        "mouse = (mx * 48, my * 32, cx * 48, cy * 32)",
        "tests/lab/test_session.py::test_replay_scales_the_mouse_keeps_the_click_frame_and_resets",
        "tests/live/test_live_tools.py::test_a_recorded_session_replays_to_the_same_frames",
    ),
    M(
        "replay-click-every-frame",
        "shaderlab/lab/session.py",
        "(abs(cw) if click and mouse[2] > 0 else -abs(cw))",
        "abs(cw)",
        "tests/lab/test_session.py::test_replay_scales_the_mouse_keeps_the_click_frame_and_resets",
    ),
    M(
        "view-nan-not-highlighted",
        "shaderlab/live/window.py",
        "if (any(isnan(v))) color = vec4(0.0, 1.0, 1.0, 1.0);",
        "if (false) color = vec4(0.0, 1.0, 1.0, 1.0);",
        "tests/live/test_live_tools.py::test_nan_and_inf_are_highlighted_in_the_target_view",
    ),
    M(
        "window-size-ignored",
        "shaderlab/live/window.py",
        "        self.lab.resize((fb[0], fb[1]))",
        "        pass",
        "tests/live/test_live_tools.py::test_resizing_the_window_renders_at_the_new_size",
    ),
    M(
        "copy-as-set-everything",
        "shaderlab/live/panel.py",
        "if name in params and p.format(params[name]) != p.format(base[name]):",
        "if name in params:",
        "tests/lab/test_session.py::test_copy_as_set_names_only_the_changes",
    ),
    # ---------------------------------------------------------------- multiple scattering bakes
    M(
        "once-bake-chain",
        "shaderlab/gl/executor.py",
        "            if changed & set(prog.uniforms) or stale_targets & {t for _, t in p.spec.reads}:\n",
        "            if changed & set(prog.uniforms):\n",
        "tests/techniques/test_multiple_scattering.py::test_a_bake_that_reads_another_bake_follows_a_new_sun",
    ),
    M(
        "light-field-tail-clamp",
        "glsl/volumetric/ms_combine.comp.glsl",
        "clamp(o10.r / o9.r, 0.0, ms_tail)",
        "clamp(o10.r / o9.r, 0.0, 0.99)",
        "tests/techniques/test_multiple_scattering.py::test_light_field_bakes_match_numpy",
    ),
    M(
        "light-field-first-order-hg-remainder",
        "glsl/volumetric/ms_scatter.comp.glsl",
        "min(phaseHG(dot(d, normalize(sun_dir)), g), lobe) / max(1.0 - msPeak(), 1e-6)",
        "phaseHG(dot(d, normalize(sun_dir)), msReducedG())",
        "tests/techniques/test_multiple_scattering.py::test_light_field_bakes_match_numpy",
    ),
    M(
        "light-field-cut-bisection-reversed",
        "glsl/volumetric/ms_grid.glsl",
        "if (mass > f) low = mu; else high = mu;",
        "if (mass > f) high = mu; else low = mu;",
        "tests/techniques/test_multiple_scattering.py::test_light_field_bakes_match_numpy",
    ),
    M(
        "light-field-one-lobe",
        "glsl/volumetric/physical.frag.glsl",
        "fieldLobe(texture(ms_order1, uvw), rd) + fieldLobe(texture(ms_field, uvw), rd)",
        "fieldLobe(texture(ms_order1, uvw) + texture(ms_field, uvw), rd)",
        "tests/techniques/test_multiple_scattering.py::test_light_field_is_within_the_target_of_full_multiple_scattering",
    ),
    M(
        "light-field-flux-lobe",
        "glsl/volumetric/physical.frag.glsl",
        "field.r * phaseHG(cos_field, g * mean_cos)",
        "field.r * phaseIsotropic()",
        "tests/techniques/test_multiple_scattering.py::test_light_field_is_within_the_target_of_full_multiple_scattering",
    ),
    # ---------------------------------------------------------------- the farm's shipped bakes
    M(
        "bake-preload-writes-nothing",
        "shaderlab/gl/bakes.py",
        "            for texture in tgl.textures:\n                texture.write(raw)",
        "            for texture in tgl.textures:\n                pass",
        "tests/lab/test_bake_shipping.py",
    ),
    M(
        "bake-ships-time-dependent",
        "shaderlab/gl/bakes.py",
        "or per_frame & set(prog.uniforms)",
        "or False",
        "tests/lab/test_bake_shipping.py",
    ),
    # ---------------------------------------------------------------- light shafts
    M(
        "shafts-no-shadow",
        "glsl/volumetric/march.glsl",
        "return mix(1.0, transmittance, saturate(light_shafts));",
        "return 1.0;",
        "tests/techniques/test_light_shafts.py",
    ),
    M(
        "shafts-samples-not-crowded",
        "glsl/sky/render.glsl",
        "p = ro + rd * (u * u * length_km);",
        "p = ro + rd * (u * length_km);",
        "tests/techniques/test_light_shafts.py",
    ),
    # ---------------------------------------------------------------- only_if (passes switched by a parameter)
    M(
        "only-if-ignored",
        "shaderlab/gl/executor.py",
        "if p.spec.only_if and not p.spec.enabled(self.params):",
        "if False:",
        "tests/scene/test_only_if.py",
    ),
    M(
        "only-if-any-value",
        "shaderlab/scene/model.py",
        "return all(values.get(name) in allowed for name, allowed in self.only_if)",
        "return all(values.get(name) in allowed or True for name, allowed in self.only_if)",
        "tests/scene/test_only_if.py",
    ),
    M(
        "fresh-range-not-clamped-high",
        "glsl/volumetric/fresh_range.frag.glsl",
        "range = max(range, c);",
        "range = min(range, c);",
        "tests/techniques/test_volumetric_perf.py",
    ),
]


def check(mutations: list[Mutation], root: Path) -> list[str]:
    """Messages for every mutation whose original text is not in its file exactly once."""
    problems = []
    for m in mutations:
        path = root / m.file
        if not path.is_file():
            problems.append(f"{m.id}: {m.file} does not exist")
            continue
        count = path.read_text().count(m.original)
        if count != 1:
            problems.append(f"{m.id}: original text found {count} times in {m.file} (expected once): {m.original!r}")
    ids = [m.id for m in mutations]
    problems += [f"duplicate mutation id {i}" for i in sorted({i for i in ids if ids.count(i) > 1})]
    return problems


def scratch_copy(destination: Path) -> Path:
    """The project's tracked and untracked-but-not-ignored files, copied into destination."""
    files = (
        subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        )
        .stdout.decode()
        .split("\0")
    )
    for name in filter(None, files):
        source = ROOT / name
        if source.is_file():
            target = destination / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    return destination


def test_python() -> str:
    """This interpreter when it has the test dependencies, else the project's .venv (bash tools/setup.sh test)."""
    import importlib.util

    venv = ROOT / ".venv" / "bin" / "python"
    if importlib.util.find_spec("moderngl") is None and venv.is_file():
        return str(venv)
    return sys.executable


def pytest_command(tests: tuple[str, ...] | list[str]) -> list[str]:
    command = [test_python(), "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests]
    if not os.environ.get("DISPLAY") and shutil.which("xvfb-run"):
        command = ["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24 -noreset", *command]
    return command


def run_tests(scratch: Path, tests, timeout: float) -> tuple[str, float, str]:
    """('pass' | 'fail' | 'timeout', seconds, last output line)."""
    env = {**os.environ, "PYTHONPATH": str(scratch), "PYTHONDONTWRITEBYTECODE": "1"}
    env.pop("CI", None)
    start = time.perf_counter()
    try:
        proc = subprocess.run(
            pytest_command(tests), cwd=scratch, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start, f"no result after {timeout:g} s"
    lines = [line for line in proc.stdout.splitlines() if line.strip()]
    last = lines[-1] if lines else proc.stderr.strip()[-200:]
    return ("pass" if proc.returncode == 0 else "fail"), time.perf_counter() - start, last


def selected(args) -> list[Mutation]:
    chosen = MUTATIONS
    if args.only:
        unknown = sorted(set(args.only) - {m.id for m in MUTATIONS})
        if unknown:
            sys.exit(f"error: unknown mutation id(s): {', '.join(unknown)} (see --list)")
        chosen = [m for m in chosen if m.id in args.only]
    if args.match:
        chosen = [m for m in chosen if args.match in m.id or args.match in m.file]
    return chosen


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="print the mutations and exit")
    parser.add_argument("--only", nargs="+", metavar="ID", help="run only these mutation ids")
    parser.add_argument("--match", metavar="TEXT", help="run only mutations whose id or file contains TEXT")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per test run (a hang counts as killed)")
    parser.add_argument("--json", metavar="FILE", help="write the results as JSON")
    parser.add_argument("--keep", action="store_true", help="keep the scratch copy and print where it is")
    args = parser.parse_args(argv)

    problems = check(MUTATIONS, ROOT)
    if problems:
        print("error: stale mutations (re-target them in tools/mutate.py):", file=sys.stderr)
        for p in problems:
            print(f"  {p}", file=sys.stderr)
        return 2
    mutations = selected(args)
    if args.list:
        for m in mutations:
            print(f"{m.id:32} {m.file:36} {' '.join(m.tests)}")
        print(f"{len(mutations)} mutations")
        return 0

    scratch = Path(tempfile.mkdtemp(prefix="shaderlab-mutate-"))
    try:
        scratch_copy(scratch)
        baseline_tests = sorted({t for m in mutations for t in m.tests})
        status, seconds, last = run_tests(scratch, baseline_tests, args.timeout * 4)
        print(f"baseline: {len(baseline_tests)} test selections {status} in {seconds:.0f} s ({last})", flush=True)
        if status != "pass":
            print("error: the mapped tests fail without any mutation; fix that first", file=sys.stderr)
            return 2
        results = []
        print(f"{'mutation':32} {'file':36} {'result':9} {'s':>5}  tests", flush=True)
        for m in mutations:
            path = scratch / m.file
            original = path.read_text()
            path.write_text(original.replace(m.original, m.replacement, 1))
            try:
                status, seconds, last = run_tests(scratch, m.tests, args.timeout)
            finally:
                path.write_text(original)
            outcome = "SURVIVED" if status == "pass" else "killed"
            results.append(
                {
                    "id": m.id,
                    "file": m.file,
                    "outcome": outcome,
                    "status": status,
                    "seconds": round(seconds, 1),
                    "tests": list(m.tests),
                    "last": last,
                }
            )
            print(f"{m.id:32} {m.file:36} {outcome:9} {seconds:5.0f}  {' '.join(m.tests)}", flush=True)
        killed = sum(r["outcome"] == "killed" for r in results)
        rate = 100.0 * killed / len(results) if results else 0.0
        survivors = [r["id"] for r in results if r["outcome"] != "killed"]
        print(f"\nkilled {killed} of {len(results)} mutations: {rate:.1f} %")
        if survivors:
            print(f"survived: {', '.join(survivors)} (each must be fixed by a test or explained in docs/testing.md)")
        if args.json:
            Path(args.json).write_text(
                json.dumps({"killed": killed, "total": len(results), "rate": rate, "results": results}, indent=2)
            )
        return 0
    finally:
        if args.keep:
            print(f"scratch copy kept in {scratch}")
        else:
            shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
