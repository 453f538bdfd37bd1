"""`jaxcontact cache info` and `jaxcontact cache clear`: the compiled-executable cache."""

from .._util.compiled import cache_info, clear_cache


def add_parser(subparsers) -> None:
    cache = subparsers.add_parser(
        "cache",
        help="show or clear jaxcontact's cache of compiled executables",
        description="jaxcontact keeps the compiled executables of its own entry points (collide, the fits) "
        "between processes, so that a new process answers without compiling again. The cache lives in the "
        "user's cache directory; JAXCONTACT_CACHE_DIR moves it, and setting it to an empty string turns it "
        "off. It never changes JAX's own configuration.",
    )
    cache.add_argument(
        "action", choices=("info", "clear"), help="info: where it is and its size; clear: empty it"
    )
    cache.set_defaults(func=run)


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n} B"  # (unreached)


def run(args) -> int:
    """Print the cache's directory, entries and size; with `clear`, empty it first."""
    if args.action == "clear":
        info = clear_cache()
        if info.directory is None:
            print("the cache is off (JAXCONTACT_CACHE_DIR is empty): nothing to clear")
        else:
            print(f"cleared {info.entries} entries ({_size(info.size)}) from {info.directory}")
        return 0
    info = cache_info()
    if info.directory is None:
        print("the cache is off (JAXCONTACT_CACHE_DIR is empty)")
    else:
        print(f"directory: {info.directory}")
        print(f"entries: {info.entries}")
        print(f"size: {_size(info.size)}")
    return 0
