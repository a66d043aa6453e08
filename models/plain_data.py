"""Plain-data files for nested Python values: a JSON tree plus numeric arrays in one ``.npz``, never pickle.

``save_tree(path, value)`` writes a nested value of dicts (string keys), lists, tuples, strings, numbers, None,
numpy arrays of numeric or boolean dtype and scipy CSR matrices; ``load_tree(path)`` reads it back with
``allow_pickle=False``, so a planted or damaged file can at worst fail to load: it cannot run code. Used for the
FE wheelset cache (the Exudyn FEM interface's data).
"""

from __future__ import annotations

import json

import numpy as np

_TREE = "__tree__"


class PlainDataError(ValueError):
    """A value that is not plain data, or a file that is not a plain-data tree."""


def _encode(value, arrays: list):
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else {"float": repr(float(value))}
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise PlainDataError(f"array of dtype {value.dtype} is not plain data")
        arrays.append(value)
        return {"array": len(arrays) - 1}
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise PlainDataError("dict keys must be strings")
        return {"dict": {k: _encode(v, arrays) for k, v in value.items()}}
    if isinstance(value, (list, tuple)):
        return {"list" if isinstance(value, list) else "tuple": [_encode(v, arrays) for v in value]}
    if type(value).__name__ in ("csr_matrix", "csr_array"):
        csr = value.tocsr()
        return {"csr": [_encode(csr.data, arrays), _encode(csr.indices, arrays), _encode(csr.indptr, arrays),
                        list(csr.shape)]}
    raise PlainDataError(f"{type(value).__name__} is not plain data")


def _decode(node, arrays):
    if node is None or isinstance(node, (bool, str, int, float)):
        return node
    if not (isinstance(node, dict) and len(node) == 1):
        raise PlainDataError("malformed tree")
    (kind, body), = node.items()
    if kind == "array":
        return arrays[f"a{int(body)}"]
    if kind == "float":
        return float(body)
    if kind == "dict":
        return {k: _decode(v, arrays) for k, v in body.items()}
    if kind in ("list", "tuple"):
        items = [_decode(v, arrays) for v in body]
        return items if kind == "list" else tuple(items)
    if kind == "csr":
        from scipy.sparse import csr_matrix

        data, indices, indptr = (_decode(v, arrays) for v in body[:3])
        return csr_matrix((data, indices, indptr), shape=tuple(int(n) for n in body[3]))
    raise PlainDataError(f"unknown node {kind!r}")


def save_tree(path, value) -> None:
    """Write ``value`` (plain data, see the module doc) to ``path`` (.npz), atomically."""
    from contact.files import atomic_write_npz

    arrays: list = []
    tree = json.dumps(_encode(value, arrays))
    atomic_write_npz(path, **{_TREE: np.array(tree)}, **{f"a{k}": a for k, a in enumerate(arrays)})


def load_tree(path):
    """Read a value written by :func:`save_tree`; any damage raises (OSError, ValueError or KeyError kinds)."""
    with np.load(path, allow_pickle=False) as z:
        if _TREE not in z.files:
            raise PlainDataError(f"{path}: not a plain-data tree")
        arrays = {k: z[k] for k in z.files if k != _TREE}
        tree = json.loads(str(z[_TREE]))
    return _decode(tree, arrays)
