"""The disk cache of compiled heyoka integrators: pickles that only this user can have written.

A pickle runs code when it is loaded, so the cache trusts nothing it did not write itself:

* the folder (``$NTRAILER_CACHE`` or ``~/.cache/ntrailer``) is created owner-only (0700); a folder
  or entry that is not owned by this user, or that the group or others can write, is refused with a
  :class:`CacheWarning` and the cache is not used (the run compiles instead);
* every entry is signed: an HMAC-SHA256 of its bytes under a per-user key kept in the folder with
  mode 0600 (``key``), checked before the pickle is loaded; an entry whose signature does not match
  (an older version's, or one planted there) is never loaded: the run compiles and rewrites it.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import pickle
import secrets
import stat
import warnings
from pathlib import Path

__all__ = ["CacheWarning", "cache_dir", "load", "store"]

_KEY_NAME = "key"
_MAC_BYTES = 32
_WARNED: set[str] = set()


class CacheWarning(UserWarning):
    """The compiled-integrator cache was not used because it is not safe (or not writable).

    Examples
    --------
    >>> issubclass(CacheWarning, UserWarning)
    True
    """


def cache_dir() -> Path:
    """Where compiled integrators are kept between processes: ``$NTRAILER_CACHE`` (when set and not empty), else
    ``~/.cache/ntrailer``.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import os
    >>> cache_dir() == Path(os.environ.get("NTRAILER_CACHE", Path.home() / ".cache" / "ntrailer"))
    True
    """
    given = os.environ.get("NTRAILER_CACHE", "")
    return Path(given) if given.strip() else Path.home() / ".cache" / "ntrailer"  # empty: the default, not here


def _warn(message: str) -> None:
    if message not in _WARNED:
        _WARNED.add(message)
        warnings.warn(CacheWarning(message), stacklevel=3)


def _unsafe(st: os.stat_result) -> str | None:
    if st.st_uid != os.geteuid():
        return "is not owned by this user"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return "can be written by other users"
    return None


def _folder(create: bool) -> Path | None:
    """The cache folder when it is safe to use (created owner-only when ``create``), else ``None``."""
    d = cache_dir()
    try:
        if create:
            d.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.stat(d, follow_symlinks=False)
    except OSError:
        return None
    if not stat.S_ISDIR(st.st_mode):
        _warn(f"the cache {str(d)!r} is not a folder; compiled integrators are not cached")
        return None
    why = _unsafe(st)
    if why:
        _warn(f"the cache folder {str(d)!r} {why}; it is not used (make it owner-only: chmod 700, or set "
              "NTRAILER_CACHE to a folder of your own)")
        return None
    return d


def _key(d: Path, create: bool) -> bytes | None:
    path = d / _KEY_NAME
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    except FileNotFoundError:
        if not create:
            return None
        key = secrets.token_bytes(32)
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
        except FileExistsError:  # another process made it meanwhile
            return _key(d, create=False)
        except OSError:
            return None
        with os.fdopen(fd, "wb") as fh:
            fh.write(key)
        return key
    except OSError:
        return None
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if _unsafe(st) or st.st_mode & (stat.S_IRGRP | stat.S_IROTH):
            _warn(f"the cache key {str(path)!r} is readable or writable by others, or not yours; the cache is "
                  "not used (delete the folder to start afresh)")
            return None
        key = fh.read()
    return key if len(key) == 32 else None


def _mac(key: bytes, name: str, body: bytes) -> bytes:
    # the entry's name is signed with its body: a signed entry copied under another entry's name is not loaded
    return hmac.new(key, name.encode() + b"\0" + body, hashlib.sha256).digest()


def _usable(create: bool) -> tuple[Path, bytes] | None:
    """The folder and this user's key, when the cache is safe to use (made when ``create``)."""
    d = _folder(create)
    key = None if d is None else _key(d, create)
    return None if key is None else (d, key)


def load(name: str):
    """The object cached under ``name``, or ``None`` (absent, unsafe, unsigned or damaged).

    Parameters
    ----------
    name : str
        The entry.

    Returns
    -------
    object or None

    Examples
    --------
    >>> import os, tempfile
    >>> saved = os.environ.get("NTRAILER_CACHE")
    >>> os.environ["NTRAILER_CACHE"] = tempfile.mkdtemp()      # a cache of its own for the example
    >>> load("nothing-here") is None
    True
    >>> _ = os.environ.pop("NTRAILER_CACHE") if saved is None else os.environ.update(NTRAILER_CACHE=saved)
    """
    usable = _usable(create=False)
    if usable is None:
        return None
    d, key = usable
    try:
        fd = os.open(d / name, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError:
        return None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        _warn(f"the cache entry {str(d / name)!r} is not a file; it is not loaded (remove it)")
        return None
    with os.fdopen(fd, "rb") as fh:
        why = _unsafe(st)
        if why:
            _warn(f"the cache entry {str(d / name)!r} {why}; it is not loaded")
            return None
        try:
            data = fh.read()
        except OSError:
            return None
    mac, body = data[:_MAC_BYTES], data[_MAC_BYTES:]
    if len(mac) < _MAC_BYTES or not hmac.compare_digest(mac, _mac(key, name, body)):
        return None  # not signed by this user's key (an older version's entry, or planted): never loaded, rewritten
    try:
        return pickle.loads(body)
    except Exception:  # signed by us but written by another version: compile again
        return None


def store(name: str, obj) -> bool:
    """Sign and write ``obj`` under ``name`` (temporary file, then rename); ``False`` when the cache
    cannot be used (a read-only home must not stop a run).

    Parameters
    ----------
    name : str
        The entry.
    obj : object
        Anything picklable.

    Returns
    -------
    bool
        Whether it was stored.

    Examples
    --------
    >>> import os, tempfile
    >>> saved = os.environ.get("NTRAILER_CACHE")
    >>> os.environ["NTRAILER_CACHE"] = tempfile.mkdtemp()      # a cache of its own for the example
    >>> store("example", {"x": 1}), load("example")
    (True, {'x': 1})
    >>> _ = os.environ.pop("NTRAILER_CACHE") if saved is None else os.environ.update(NTRAILER_CACHE=saved)
    """
    usable = _usable(create=True)
    if usable is None:
        return False
    d, key = usable
    body = pickle.dumps(obj)
    tmp = d / f".{name}.{secrets.token_hex(6)}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(_mac(key, name, body) + body)
        os.replace(tmp, d / name)
        return True
    except OSError:
        Path(tmp).unlink(missing_ok=True)
        return False
