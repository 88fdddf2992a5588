"""Writes the bad-input corpus tests/bad_inputs/ (one folder per case with case.toml).

Run from anywhere: `.venv/bin/python tools/make_bad_inputs.py`. Edit the cases here, not the folders.
"""

import json
import shutil
from pathlib import Path

import numpy as np

root = Path(__file__).resolve().parent.parent / "tests" / "bad_inputs"
shutil.rmtree(root, ignore_errors=True)
root.mkdir()
OK = "void mainImage(out vec4 c, in vec2 p) { c = vec4(p / iResolution.xy, 0.0, 1.0); }\n"
PASS = '[[passes]]\nkind = "fullscreen"\nprogram = "main.glsl"\n'
R = ["render", "scene.toml", "-o", "out.png"]
cases = []


def case(name, files, args, code, message):
    cases.append((name, files, args, code, message))


def scene(text):
    return {"scene.toml": text, "main.glsl": OK}


case("malformed_toml", scene('title = "unterminated\n' + PASS), R, 2, "scene.toml:1: invalid TOML")
case(
    "malformed_toml_later_line", scene('title = "x"\n\n\nsize = [1, = 2]\n' + PASS), R, 2, "scene.toml:4: invalid TOML"
)
case(
    "scene_not_utf8",
    {"scene.toml": b'title = "\xff\xfe"\n', "main.glsl": OK},
    R,
    2,
    "scene.toml: scene file is not UTF-8 text",
)
case("unknown_top_key", scene('titel = "x"\n' + PASS), R, 2, "unknown key 'titel' (did you mean 'title'?)")
case(
    "misspelt_pass_key",
    scene('[[passes]]\nkind = "fullscreen"\nprogam = "main.glsl"\n'),
    R,
    2,
    "[[passes]] #1: unknown key 'progam' (did you mean 'program'?)",
)
case(
    "misspelt_target_key",
    scene('[[targets]]\nname = "t"\nfromat = "rgba8"\n' + PASS),
    R,
    2,
    "[[targets]] #1: unknown key 'fromat' (did you mean 'format'?)",
)
case(
    "misspelt_param_key",
    scene("[params.k]\ndefualt = 1.0\n" + PASS),
    R,
    2,
    "[params.k]: unknown key 'defualt' (did you mean 'default'?)",
)
case(
    "misspelt_camera_key",
    scene("[camera]\npostion = [0, 0, 3]\n" + PASS),
    R,
    2,
    "[camera]: unknown key 'postion' (did you mean 'position'?)",
)
case("wrong_type_size", scene('size = "large"\n' + PASS), R, 2, "key 'size' expected a list, found a string 'large'")
case("wrong_type_title", scene("title = 42\n" + PASS), R, 2, "key 'title' expected a string, found an integer 42")
case(
    "wrong_type_ping_pong",
    scene('[[targets]]\nname = "t"\nping_pong = "yes"\n' + PASS),
    R,
    2,
    "key 'ping_pong' expected true or false, found a string 'yes'",
)
case(
    "wrong_type_param_default",
    scene('[params.k]\ndefault = "high"\n' + PASS),
    R,
    2,
    "[params.k]: key 'default' expected a number, true/false or a list of 2-4 numbers",
)
case(
    "param_default_out_of_range",
    scene("[params.k]\ndefault = 3.0\nrange = [0.0, 1.0]\n" + PASS),
    R,
    2,
    "parameter 'k' = 3.0 is outside its range [0, 1]",
)
case(
    "param_range_reversed",
    scene("[params.k]\ndefault = 0.5\nrange = [1.0, 0.0]\n" + PASS),
    R,
    2,
    "key 'range' must be [low, high] with low <= high",
)
case(
    "preset_value_out_of_range",
    scene("[params.k]\ndefault = 0.5\nrange = [0.0, 1.0]\n[presets.loud]\nk = 9.0\n" + PASS),
    R,
    2,
    "[presets.loud] k: parameter 'k' = 9.0 is outside its range [0, 1]",
)
case(
    "fov_out_of_range",
    scene("[camera]\nfov = 200.0\n" + PASS),
    R,
    2,
    "[camera]: key 'fov' must be below 180 degrees, found 200.0",
)
case(
    "unknown_pass_kind",
    scene('[[passes]]\nkind = "fragmnt"\nprogram = "main.glsl"\n'),
    R,
    2,
    "kind 'fragmnt' is not valid",
)
case(
    "unknown_format",
    scene('[[targets]]\nname = "t"\nformat = "rgb9"\n' + PASS),
    R,
    2,
    "format 'rgb9' is not valid (did you mean 'rgba8'?)",
)
case(
    "unknown_when",
    scene('[[targets]]\nname = "t"\n[[passes]]\nkind = "fullscreen"\nprogram = "main.glsl"\nwhen = "always"\n'),
    R,
    2,
    "when 'always' is not valid; expected one of: once, every-frame",
)
case(
    "unknown_read_target",
    scene('[[targets]]\nname = "history"\n' + PASS + 'reads = ["histroy"]\n'),
    R,
    2,
    "reads names unknown target 'histroy' (did you mean 'history'?)",
)
case(
    "duplicate_target",
    scene('[[targets]]\nname = "t"\n[[targets]]\nname = "t"\n' + PASS),
    R,
    2,
    "[[targets]] #2: target name 't' is used twice",
)
case(
    "missing_program",
    scene('[[passes]]\nkind = "fullscreen"\nprogram = "nope.glsl"\n'),
    R,
    2,
    "[[passes]] #1: program 'nope.glsl' not found",
)
case(
    "missing_include",
    {"scene.toml": PASS, "main.glsl": '#include "nope.glsl"\n' + OK},
    R,
    1,
    'main.glsl:1: cannot find include "nope.glsl"',
)
case(
    "missing_texture",
    scene('[[targets]]\nname = "t"\nfile = "gone.png"\n' + PASS),
    R,
    2,
    "[[targets]] #1: texture file 'gone.png' not found",
)
case(
    "include_cycle",
    {
        "scene.toml": PASS,
        "main.glsl": '#include "a.glsl"\n' + OK,
        "a.glsl": '#include "b.glsl"\n',
        "b.glsl": '#include "a.glsl"\n',
    },
    R,
    1,
    "b.glsl:1: include cycle: main.glsl -> a.glsl -> b.glsl -> a.glsl",
)
case(
    "compile_error_root",
    {
        "scene.toml": PASS,
        "main.glsl": "void mainImage(out vec4 c, in vec2 p) {\n    float x = 1.0;\n    c = vec4(y);\n}\n",
    },
    R,
    1,
    "main.glsl:3: error: `y' undeclared",
)
case(
    "compile_error_include",
    {
        "scene.toml": PASS,
        "main.glsl": '#include "lib.glsl"\n' + OK,
        "lib.glsl": "float helper() {\n    return 1.0 +;\n}\n",
    },
    R,
    1,
    "lib.glsl:2: error: syntax error",
)
case(
    "link_error",
    {
        "scene.toml": '[[passes]]\nkind = "mesh"\nvertex = "v.glsl"\nfragment = "f.glsl"\nmesh = { generator = "plane" }\n',
        "v.glsl": "out vec3 vA;\nvoid main() { vA = in_position; gl_Position = vec4(in_position, 1.0); }\n",
        "f.glsl": "in vec3 vB;\nvoid main() { fragColor = vec4(vB, 1.0); }\n",
    },
    R,
    1,
    "v.glsl, f.glsl: link error: fragment shader input `vB' has no matching output",
)
case(
    "binary_shader", {"scene.toml": PASS, "main.glsl": b"\x7fELF\x00\x01\x02binary"}, R, 1, "main.glsl: not a text file"
)
case("empty_shader", {"scene.toml": PASS, "main.glsl": "\n\n"}, R, 1, "main.glsl: shader file is empty")
case(
    "no_main_or_mainimage",
    {"scene.toml": PASS, "main.glsl": "float f() { return 1.0; }\n"},
    R,
    1,
    "main.glsl: defines neither main() nor mainImage(out vec4, in vec2)",
)
case(
    "corrupt_png",
    scene('[[targets]]\nname = "tex"\nfile = "tex.png"\n' + PASS + 'reads = ["tex"]\n')
    | {"tex.png": b"\x89PNG\r\n\x1a\n\x00\x00garbage"},
    R,
    2,
    "tex.png (target 'tex'): cannot read image",
)
case(
    "png_into_3d_target",
    scene('[[targets]]\nname = "vol"\nkind = "3d"\nfile = "tex.png"\n' + PASS) | {"tex.png": "PNG"},
    R,
    2,
    "a 3d target cannot load a 2D image",
)
case(
    "npy_wrong_shape",
    scene('[[targets]]\nname = "vol"\nkind = "3d"\nformat = "r32f"\nfile = "d.npy"\n' + PASS)
    | {"d.npy": ("npy", np.zeros((4, 4), "f4"))},
    R,
    2,
    "d.npy (target 'vol'): expected an array of shape (nz, ny, nx) or (nz, ny, nx, c) with c <= 4, found shape (4, 4)",
)
case(
    "npy_wrong_dtype",
    scene('[[targets]]\nname = "vol"\nkind = "3d"\nformat = "r32f"\nfile = "d.npy"\n' + PASS)
    | {"d.npy": ("npy", np.zeros((2, 2, 2), "i4"))},
    R,
    2,
    "expected a float32 array, found dtype int32",
)
case(
    "npy_nan",
    scene('[[targets]]\nname = "vol"\nkind = "3d"\nformat = "r32f"\nfile = "d.npy"\n' + PASS)
    | {"d.npy": ("npy", np.array([[[0.0, np.nan]]], "f4"))},
    R,
    2,
    "array contains NaN or infinite values",
)
case(
    "npy_size_mismatch",
    scene('[[targets]]\nname = "vol"\nkind = "3d"\nformat = "r32f"\nsize = [4, 4, 4]\nfile = "d.npy"\n' + PASS)
    | {"d.npy": ("npy", np.zeros((2, 3, 4), "f4"))},
    R,
    2,
    "file has size [4, 3, 2] but the target declares size [4, 4, 4]",
)
case(
    "size_zero",
    scene(PASS),
    R + ["--size", "0x10"],
    2,
    "argument --size: width and height must be at least 1, found '0x10'",
)
case("size_negative", scene(PASS), R + ["--size=-5x5"], 2, "width and height must be at least 1, found '-5x5'")
case(
    "size_non_numeric",
    scene(PASS),
    R + ["--size", "widexhigh"],
    2,
    "expected WIDTHxHEIGHT such as 640x360, found 'widexhigh'",
)
case(
    "size_larger_than_driver_max",  # a stateless scene would render in tiles; one with history cannot
    scene('[[targets]]\nname = "history"\nping_pong = true\n' + PASS),
    R + ["--size", "100000x4"],
    2,
    "size [100000, 4] exceeds this driver's maximum 2d texture size",
)
case(
    "target_larger_than_driver_max",
    scene('[[targets]]\nname = "big"\nsize = [4, 70000]\n' + PASS),
    R,
    2,
    "target 'big': size [4, 70000] exceeds this driver's maximum 2d texture size",
)
case(
    "3d_target_too_large_for_memory",
    scene('[[targets]]\nname = "vol"\nkind = "3d"\nsize = [2048, 2048, 2048]\nformat = "rgba32f"\n' + PASS),
    R,
    2,
    "target 'vol': size [2048, 2048, 2048] (rgba32f) needs 128.0 GiB, more than half of this machine's memory",
)
VEC = (
    "[params.sun]\ndefault = [0.0, 1.0, 0.0]\n[params.on]\ndefault = true\n[params.k]\ndefault = 0.5\nrange = [0.0, 1.0]\n"
    + PASS
)
case(
    "set_undeclared",
    scene(VEC),
    R + ["--set", "kk=1"],
    2,
    "--set kk=1: scene 'scene' declares no parameter 'kk' (did you mean 'k'?); it declares: sun, on, k",
)
case("set_nan", scene(VEC), R + ["--set", "k=nan"], 2, "--set k=nan: parameter 'k' must be finite, found nan")
case(
    "set_out_of_range",
    scene(VEC),
    R + ["--set", "k=1.5"],
    2,
    "--set k=1.5: parameter 'k' = 1.5 is outside its range [0, 1]",
)
case(
    "set_vector_wrong_arity",
    scene(VEC),
    R + ["--set", "sun=0,1"],
    2,
    "'sun' is a vec3 and takes 3 comma-separated numbers, found 2 value(s) '0,1'",
)
case(
    "set_not_a_number", scene(VEC), R + ["--set", "k=half"], 2, "--set k=half: expected a number for 'k', found 'half'"
)
case(
    "set_bad_bool",
    scene(VEC),
    R + ["--set", "on=maybe"],
    2,
    "--set on=maybe: expected true or false for 'on', found 'maybe'",
)
case("set_without_equals", scene(VEC), R + ["--set", "k"], 2, "--set k: expected NAME=VALUE")
case(
    "unknown_preset",
    scene("[params.k]\ndefault = 0.5\n[presets.storm]\nk = 1.0\n" + PASS),
    R + ["--preset", "strom"],
    2,
    "--preset: scene 'scene' has no preset 'strom' (did you mean 'storm'?); its presets are: storm",
)
case(
    "output_folder_missing",
    scene(PASS),
    ["render", "scene.toml", "-o", "no/such/dir/out.png"],
    2,
    "-o no/such/dir/out.png: folder 'no/such/dir' does not exist",
)
case(
    "output_folder_not_writable",
    scene(PASS),
    ["render", "scene.toml", "-o", "/proc/out.png"],
    2,
    "-o /proc/out.png: folder '/proc' is not writable",
)
case(
    "output_unknown_type",
    scene(PASS),
    ["render", "scene.toml", "-o", "out.tiff"],
    2,
    "-o out.tiff: unknown output type '.tiff'",
)
case("unknown_target_flag", scene(PASS), R + ["--target", "radiance"], 2, "--target radiance: no target 'radiance'")
case(
    "texture_flag_unknown_target",
    scene('[[targets]]\nname = "density"\n' + PASS),
    R + ["--texture", "densty=x.npy"],
    2,
    "--texture densty=x.npy: scene 'scene' has no target 'densty' (did you mean 'density'?)",
)
case(
    "texture_flag_missing_file",
    scene('[[targets]]\nname = "density"\n' + PASS),
    R + ["--texture", "density=gone.npy"],
    2,
    "--texture density=gone.npy: texture 'density': file gone.npy not found",
)
case(
    "camera_flag_bad_key",
    scene(PASS),
    R + ["--camera", "postion=0,0,4"],
    2,
    "--camera postion=0,0,4: unknown key 'postion' (did you mean 'position'?)",
)
case(
    "camera_flag_wrong_arity",
    scene(PASS),
    R + ["--camera", "position=0,4"],
    2,
    "--camera position=0,4: 'position' takes 3 number(s), found 2",
)
case("frames_zero", scene(PASS), R + ["--frames", "0"], 2, "argument --frames: must be greater than 0, found '0'")
case(
    "unknown_scene_name",
    {},
    ["render", "feedbak", "-o", "out.png"],
    2,
    "no scene named 'feedbak' (did you mean 'feedback'?)",
)
case(
    "missing_file_non_ascii",
    {},
    ["render", "nüage manquant.glsl", "-o", "out.png"],
    2,
    "nüage manquant.glsl: file not found",
)
case(
    "compile_error_path_with_spaces_and_accents",
    {"dossier é/ombre portée.glsl": "void mainImage(out vec4 c, in vec2 p) {\n    c = vec4(nuage);\n}\n"},
    ["render", "dossier é/ombre portée.glsl", "-o", "out.png"],
    1,
    "dossier é/ombre portée.glsl:2: error: `nuage' undeclared",
)
case(
    "ok_path_with_spaces_and_accents",
    {"mes scènes/ciel étoilé.toml": PASS.replace("main.glsl", "prog ramme.glsl"), "mes scènes/prog ramme.glsl": OK},
    ["render", "mes scènes/ciel étoilé.toml", "-o", "sortie été.png", "--size", "8x8"],
    0,
    "",
)

for i, (name, files, args, code, message) in enumerate(cases, 1):
    d = root / f"{i:02d}-{name}"
    d.mkdir()
    for rel, content in files.items():
        p = d / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, tuple):
            np.save(p, content[1])
        elif content == "PNG":
            from PIL import Image

            Image.new("RGBA", (2, 2), (255, 0, 0, 255)).save(p)
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, "utf-8")
    meta = f"args = {json.dumps(args, ensure_ascii=False)}\ncode = {code}\nmessage = {json.dumps(message, ensure_ascii=False)}\n"
    (d / "case.toml").write_text(meta, "utf-8")
print(len(cases))
