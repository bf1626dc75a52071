"""symkin's one output layer: every file symkin writes for a user goes through here.

* :class:`FolderTransaction` -- a folder of generated files (``symkin export``): built in a locked
  temporary folder next to it and swapped in file by file only when everything succeeded; one
  writer at a time (an exclusive lock on the folder); ownership by ``.symkin-manifest.json``.
* :func:`write_file` -- one file (``derive``, ``draw``, ``plan``, ``excite``, ``identify``: ``--out``
  and ``--plot``): atomic (temporary file, rename: a link at the target is replaced, never
  followed), under the folder's lock, replacing an existing file only when the manifest records it
  as the same kind of output (or with ``--force``); :func:`check_replaceable` says so before the work.
* :func:`atomic_path` -- a plain atomic write (temporary file, rename), for the Python API.
* :func:`clean_temporaries` -- remove what killed runs left behind.

Text placed inside generated files is escaped by :mod:`symkin.escaping`.
"""
from .locking import Busy, atomic_path, locked_folder, remove_stale_temporaries
from .manifest import MANIFEST, Entry, Manifest, ManifestError, file_sha256
from .transaction import FolderTransaction, Outcome, check_replaceable, clean_temporaries, write_file

__all__ = ["FolderTransaction", "Outcome", "write_file", "check_replaceable", "atomic_path", "clean_temporaries", "locked_folder",
           "remove_stale_temporaries", "Busy", "Manifest", "ManifestError", "Entry", "MANIFEST", "file_sha256"]
