"""What a Lab shows of the values inside its shaders: printf lines, failed asserts, NaN and Inf.

`Debugging` is a part of `Lab`. Only passes whose program includes `shaderlab/debug.glsl` have a
debug buffer; it holds the printf records of the pass's last run and the assert failures summed
over its runs, and is read when asked (`printf_lines()`, `assert_failures()`), never while frames
render, so frames keep their pace. `check_finite()` is a numpy read of every float target. Coordinates are those of gl_FragCoord (row 0 at
the bottom) and gl_GlobalInvocationID.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..base.errors import UsageError
from ..planning.debug import AssertFailure, PrintRecord, decode, failures, sort_records

if TYPE_CHECKING:
    import numpy as np
else:
    from ..base.lazy import numpy as np


__all__ = ["Debugging", "FiniteProblem"]


@dataclass(frozen=True)
class FiniteProblem:
    """NaN or Inf texels of one target after a frame."""

    target: str
    nan: int
    inf: int
    first: tuple[tuple[int, ...], ...]  # the first coordinates, (x, y) or (x, y, z), in raster order

    def text(self) -> str:
        coords = ", ".join("(" + ", ".join(map(str, c)) + ")" for c in self.first)
        more = ", ..." if self.nan + self.inf > len(self.first) else ""
        return f"target '{self.target}': {self.nan} NaN and {self.inf} Inf value(s); first at {coords}{more}"


def _stage(p: Any, call_id: int) -> str:
    if p.spec.kind == "compute" and not p.fallback:
        return "compute"
    return "vertex" if call_id < 256 else "fragment"


def _whole(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise UsageError(f"{what}: expected a whole number of 0 or more, found {value!r}")
    return int(value)


class Debugging:
    """printf, assert and finite-value checks of a Lab (see the module's docstring)."""

    executor: Any
    plan: Any

    def _debug_words(self) -> list[tuple[Any, list[PrintRecord], int, list[AssertFailure]]]:
        """Per pass with printf or assert calls: (pass, printf records, records not kept, failures)."""
        out = []
        for words in self.executor.debug.read():
            p = words.plan
            records = sort_records(decode(p.debug, words.prints, words.print_records))
            failed = failures(p.debug, words.counters, words.asserts, words.assert_records)
            out.append((p, records, words.dropped, failed))
        return out

    def printf_choose(
        self, pixel: tuple[int, int] | None = None, invocation: tuple[int, int, int] | None = None
    ) -> Any:
        """Which fragment prints (`pixel`, gl_FragCoord; None: none) and which compute invocation
        (`invocation`, gl_GlobalInvocationID; None: every one) from the next frame on."""
        self.executor.debug.pixel = None if pixel is None else tuple(_whole(v, "printf pixel") for v in pixel)
        self.executor.debug.invocation = (
            None if invocation is None else tuple(_whole(v, "printf invocation") for v in invocation)
        )
        return self

    def printf_at(self, x: int, y: int) -> list[str]:
        """Render the next frame with the fragment at pixel (x, y) printing (gl_FragCoord: row 0 at the
        bottom) and return the printf lines of that frame."""
        self.printf_choose(pixel=(x, y), invocation=self.executor.debug.invocation)
        self.step()  # type: ignore[attr-defined]
        return self.printf_lines()

    def printf_records(self) -> list[PrintRecord]:
        """The printf records of the last run of every pass, in pass order, then invocation order."""
        return [record for _, records, _, _ in self._debug_words() for record in records]

    def printf_lines(self) -> list[str]:
        """The printf records as text, `file:line: (x, y) ...`, and a count of those not kept."""
        lines = []
        for p, records, dropped, _ in self._debug_words():
            lines += [r.text(_stage(p, r.call.id)) for r in records]
            if dropped:
                lines.append(f"{p.spec.label}: {dropped} more printf record(s) did not fit and were not kept")
        return lines

    def assert_failures(self) -> list[AssertFailure]:
        """Every assert call that failed in the frames rendered so far (or since `clear_asserts()`): the
        invocations that failed, summed over the frames, and the first coordinates recorded."""
        return [failure for _, _, _, failed in self._debug_words() for failure in failed]

    def assert_lines(self) -> list[str]:
        return [
            failure.text(p.spec.label, _stage(p, failure.call.id))
            for p, _, _, failed in self._debug_words()
            for failure in failed
        ]

    def clear_asserts(self) -> Any:
        """Count assert failures from zero again from the next frame on."""
        self.executor.debug.clear_asserts()
        return self

    def check_finite(self, first: int = 8) -> list[FiniteProblem]:
        """NaN and Inf in every float target now (front textures; 8-bit targets cannot hold them)."""
        from ..scene.model import FORMATS

        problems = []
        for name, spec in self.plan.targets.items():
            target = spec.target
            if target.kind in ("cube", "keyboard") or FORMATS[target.format][1] == "f1":
                continue
            data = self.executor.read(name, as_float=True)
            bad_nan, bad_inf = np.isnan(data), np.isinf(data)
            bad = (bad_nan | bad_inf).any(axis=-1)
            if not bad.any():
                continue
            coords: tuple[tuple[int, ...], ...]
            if data.ndim == 3:  # (h, w, c), row 0 at the top: flipped to gl_FragCoord's rows
                rows, cols = np.nonzero(bad[::-1])
                coords = tuple((int(x), int(y)) for y, x in zip(rows[:first], cols[:first], strict=True))
            else:  # (nz, ny, nx, c)
                zs, ys, xs = np.nonzero(bad)
                coords = tuple(
                    (int(x), int(y), int(z)) for z, y, x in zip(zs[:first], ys[:first], xs[:first], strict=True)
                )
            problems.append(FiniteProblem(name, int(bad_nan.sum()), int(bad_inf.sum()), coords))
        return problems
