"""Shadertoy's keyboard texture: 256x3 texels, one column per JavaScript key code.

Row 0 is 1 while the key is down, row 1 on the frame it went down, row 2
toggles on each press. Read with `texelFetch(iChannelN, ivec2(code, row), 0).x`.
No GL here: `KeyboardState.update()` returns the texels the renderer uploads.
Offline renders hold the keys of `--keys` (or the scene's `keys`) down from
the first frame: pressed on frame 0, toggled from then on.
"""

from __future__ import annotations

import re
from dataclasses import replace
from typing import Iterable

from ..base.errors import SceneError
from ..source.preprocess import strip_comments
from .model import Scene, Target

__all__ = ["KEY_NAMES", "key_codes", "KeyboardState", "glfw_to_js", "browser_to_js", "with_keyboard"]

_SAMPLED = re.compile(r"\biChannel([0-3])\b")
_FETCHED = re.compile(r"\btexelFetch\s*\(\s*iChannel([0-3])\b")

# JavaScript key codes (KeyboardEvent.keyCode), as Shadertoy's texture uses them
KEY_NAMES = {
    "BACKSPACE": 8,
    "TAB": 9,
    "ENTER": 13,
    "SHIFT": 16,
    "CTRL": 17,
    "ALT": 18,
    "PAUSE": 19,
    "CAPSLOCK": 20,
    "ESC": 27,
    "SPACE": 32,
    "PAGEUP": 33,
    "PAGEDOWN": 34,
    "END": 35,
    "HOME": 36,
    "LEFT": 37,
    "UP": 38,
    "RIGHT": 39,
    "DOWN": 40,
    "INSERT": 45,
    "DELETE": 46,
    **{chr(c): c for c in range(ord("0"), ord("9") + 1)},
    **{chr(c): c for c in range(ord("A"), ord("Z") + 1)},
    **{f"F{i}": 111 + i for i in range(1, 13)},
}


def key_codes(items: Iterable[object], where: str) -> tuple[int, ...]:
    """Key names (A, SPACE, LEFT, ...) or codes 0-255 from a scene's `keys` or `--keys`."""
    codes = []
    for item in items:
        if isinstance(item, bool):
            item = str(item)
        if isinstance(item, int) or (isinstance(item, str) and item.strip().isdigit()):
            code = int(item)
            if not 0 <= code <= 255:
                raise SceneError(f"{where}: key code {code} is outside 0-255")
        elif isinstance(item, str) and item.strip().upper() in KEY_NAMES:
            code = KEY_NAMES[item.strip().upper()]
        else:
            from ..base.errors import closest

            names = ", ".join(k for k in KEY_NAMES if len(k) > 1)
            raise SceneError(
                f"{where}: unknown key {item!r}{closest(str(item).upper(), KEY_NAMES)}; "
                f"expected a code 0-255, a letter, a digit or one of: {names}"
            )
        codes.append(code)
    return tuple(codes)


class KeyboardState:
    """Which keys are down and which toggled, frame to frame (plain bytes: the texture's three rows)."""

    def __init__(self) -> None:
        self.down = bytearray(256)
        self.toggled = bytearray(256)

    def update(self, down: Iterable[int]) -> bytes:
        """Advance one frame with these keys down; return the 3x256 texels, row 0 first: held,
        pressed this frame, toggled (255 or 0 each)."""
        now = bytearray(256)
        for code in down:
            if 0 <= code < 256:
                now[code] = 255
        pressed = bytes(255 if n and not d else 0 for n, d in zip(now, self.down, strict=True))
        self.toggled = bytearray(t ^ p for t, p in zip(self.toggled, pressed, strict=True))
        self.down = now
        return bytes(now) + pressed + bytes(self.toggled)

    def reset(self) -> None:
        self.down = bytearray(256)
        self.toggled = bytearray(256)


def glfw_to_js(key: int) -> int | None:
    """A glfw key code as the JavaScript key code Shadertoy's texture uses, or None."""
    if 32 <= key <= 90:  # space, digits and letters share their codes with ASCII
        return key if key == 32 or key >= 48 else None
    return {
        256: 27,
        257: 13,
        258: 9,
        259: 8,
        260: 45,
        261: 46,
        262: 39,
        263: 37,
        264: 40,
        265: 38,
        266: 33,
        267: 34,
        268: 36,
        269: 35,
        280: 20,
        284: 19,
        340: 16,
        344: 16,
        341: 17,
        345: 17,
        342: 18,
        346: 18,
        **{290 + i: 112 + i for i in range(12)},
    }.get(key)


_BROWSER_KEYS = {
    "Backspace": 8,
    "Tab": 9,
    "Enter": 13,
    "Shift": 16,
    "Control": 17,
    "Alt": 18,
    "Pause": 19,
    "CapsLock": 20,
    "Escape": 27,
    " ": 32,
    "PageUp": 33,
    "PageDown": 34,
    "End": 35,
    "Home": 36,
    "ArrowLeft": 37,
    "ArrowUp": 38,
    "ArrowRight": 39,
    "ArrowDown": 40,
    "Insert": 45,
    "Delete": 46,
    **{f"F{i}": 111 + i for i in range(1, 13)},
}


def browser_to_js(key: str) -> int | None:
    """The JavaScript key code of a browser `KeyboardEvent.key` ("a", "A", "7", "ArrowLeft", " "), or None."""
    if len(key) == 1 and key.isascii() and key.isalnum():
        return ord(key.upper())
    return _BROWSER_KEYS.get(key)


def with_keyboard(scene: Scene, include_dirs: tuple[str, ...] = ()) -> tuple[Scene, str | None]:
    """The scene with held keys (`--keys`) and a keyboard texture to see them, and a warning when
    nothing will see them. A scene names its keyboard target itself; a single file gets one on a
    free iChannel its main pass samples, the ones read with texelFetch (Shadertoy's keyboard
    idiom) first, the lowest number first."""
    if not scene.keys or any(t.kind == "keyboard" for t in scene.targets.values()):
        return scene, None
    if not scene.shadertoy:
        return scene, (
            f"scene '{scene.name}' has no keyboard target, so the held keys are not seen; "
            'add one ([targets.keys] kind = "keyboard") and read it in a pass'
        )
    from .annotations import program_files
    from .channels import channel_slots

    main = scene.passes[-1]
    files = program_files([(p, ()) for p in main.sources], include_dirs, scene.sources)
    code = strip_comments("\n".join(text for _, text in files))
    slots = channel_slots(main)
    free = sorted({int(n) for n in _SAMPLED.findall(code)} - {i for i, t in enumerate(slots) if t is not None})
    fetched = [n for n in free if str(n) in _FETCHED.findall(code)]
    if not free:
        bound = ", ".join(f"iChannel{i}" for i, t in enumerate(slots) if t is not None) or "none"
        return scene, (
            f"{scene.name}: the held keys are not seen: the shader samples no free iChannel for the keyboard "
            f"texture (bound: {bound}); read it with texelFetch(iChannelN, ivec2(KEY, 0), 0) on a free channel"
        )
    channel = f"iChannel{(fetched or free)[0]}"
    targets = {**scene.targets, "keyboard": Target(name="keyboard", kind="keyboard")}
    passes = scene.passes[:-1] + (replace(main, reads=main.reads + ((channel, "keyboard"),)),)
    note = None
    if len(fetched or free) > 1:
        others = ", ".join(f"iChannel{n}" for n in (fetched or free)[1:])
        note = f"{scene.name}: the keyboard texture is on {channel} (also free and sampled: {others})"
    return replace(scene, targets=targets, passes=passes), note
