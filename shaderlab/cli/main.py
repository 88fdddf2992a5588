"""`shaderlab` COMMAND ...: the entry point, its exit codes and its one way of failing.

Exit codes: 0 success, 1 render or compile error, 2 usage or scene error (an output that cannot
be written included), 130 interrupted (Ctrl-C or SIGTERM). A user error prints one line starting
`error:` and no traceback (`--debug` shows it). Heavy imports (moderngl, numpy, Pillow) happen
inside the commands that need them.
"""

from __future__ import annotations

import atexit
import errno
import os
import signal
import sys
from typing import NoReturn

from ..base.errors import CompileError, ShaderlabError, error_prefixed
from ..base.interrupt import sigterm_as_interrupt

__all__ = ["main", "run"]

# OSErrors that mean an output cannot be written: the user's to fix, reported as usage errors
_WRITE_ERRORS = {errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOTDIR, errno.EISDIR, errno.ENOSPC, errno.EDQUOT}


def _start_timeout(seconds: float | None) -> None:
    """End the process with exit code 1 after `seconds`, even while a runaway shader blocks the driver.

    A shader that loops forever blocks inside a GL call that holds the GIL, so no
    Python thread or signal handler can run. faulthandler's watchdog is a C thread:
    at the deadline it writes to a pipe and calls _exit(1). A small reader process
    on the other end turns that into one clear message (its traceback dump is discarded).
    """
    if not seconds:
        return
    import faulthandler
    import subprocess

    read_end, write_end = os.pipe()
    message = f"error: timed out after {seconds:g} s (--timeout); a shader may loop forever\n"
    code = "import sys\nif sys.stdin.buffer.read(1):\n    sys.stderr.write(%r)\n    sys.stderr.flush()\n" % message
    subprocess.Popen([sys.executable, "-c", code], stdin=read_end, close_fds=True)
    os.close(read_end)
    global _timeout_pipe
    _timeout_pipe = os.fdopen(write_end, "w")
    faulthandler.dump_traceback_later(seconds, exit=True, file=_timeout_pipe)


_timeout_pipe = None

# commands after which the process may end without the interpreter's teardown: they close their
# files, writers and GL objects before they return
_QUICK_EXIT_COMMANDS = frozenset({"render"})
_finished: list[str] = []  # the command that returned, when it did


def _message(err: ShaderlabError) -> str:
    """The message with one `error:` prefix: one line (a compile error keeps its driver log's lines;
    elsewhere a control character, from a value the user gave, is shown escaped)."""
    text = str(err)
    if not isinstance(err, CompileError):
        import unicodedata  # only an error's message needs it

        text = "".join(ch.encode("unicode_escape").decode() if unicodedata.category(ch) == "Cc" else ch for ch in text)
    return error_prefixed(text)


def _command(argv: list[str]) -> str | None:
    """The command word of a command line, when only `--debug` comes before it (`-h` and
    `--version` before it are answered by the parser of every command)."""
    for token in argv:
        if token != "--debug":
            return None if token.startswith("-") else token
    return None


def main(argv: list[str] | None = None) -> int:
    """Run one command line (default: this process's arguments); return its exit code."""
    from .parser import build_parser

    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    previous = None
    try:
        previous = sigterm_as_interrupt()
        args = build_parser(_command(argv)).parse_args(argv)
        if not args.command:
            build_parser().print_help()
            return 2
        _start_timeout(getattr(args, "timeout", None))
        code: int = args.run(args)
        if sys.stdout is not None:  # None: started with standard output closed (`>&-`)
            sys.stdout.flush()  # a closed pipe shows here, inside the handler, not at interpreter exit
        _finished.append(args.command)
        return code
    except BrokenPipeError:
        # `shaderlab list | head -2`: the reader has gone; stop quietly as cat and ls do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a tool stopped by a closed pipe
    except ShaderlabError as err:
        if debug:
            raise
        print(_message(err), file=sys.stderr)
        return err.exit_code
    except OSError as err:
        if debug or err.errno not in _WRITE_ERRORS:
            raise
        where = f"{err.filename}: " if err.filename else ""
        print(f"error: cannot write {where}{err.strerror}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def run() -> NoReturn:
    """The `shaderlab` program (`python -m shaderlab`, the console script): `main()` on this
    process's arguments, then the end of the process.

    After a render that returned, the process ends without the interpreter's teardown (freeing every
    module and, through them, the GL driver's state: a tenth of a one-image render's CPU time, and
    the OS frees it all anyway). What shutdown does that matters still happens: the atexit handlers
    run (temporary folders, worker pools, Ray) and the standard streams are flushed; a process with
    another thread still running, or whose streams cannot be flushed, shuts down as usual."""
    _finished.clear()
    code = main()
    if _finished and _finished[-1] in _QUICK_EXIT_COMMANDS and _only_thread():
        try:
            sys.stdout.flush()
            sys.stderr.flush()
            atexit._run_exitfuncs()
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError, AttributeError):  # a stream closed, or None when started without one
            sys.exit(code)
        os._exit(code)
    sys.exit(code)


def _only_thread() -> bool:
    threading = sys.modules.get("threading")
    return threading is None or threading.active_count() == 1
