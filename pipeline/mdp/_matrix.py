"""The few matrix operations the MDP code needs, for dense ndarrays and CSR arrays alike.

Every model in :mod:`pipeline.mdp` is handled through its *row form*: a 2-D matrix of
shape ``(S*A, S)`` whose row ``s*A + a`` is the successor distribution (or reward) of
``(s, a)``. A dense ``[S, A, S]`` array gives that form by a free reshape, a
``scipy.sparse`` model is stored in it. These helpers let one code path serve both.
"""

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

#: A matrix in row form: a dense 2-D ndarray or a ``scipy.sparse.csr_array``.
Matrix = np.ndarray | sp.csr_array


def is_sparse(x: object) -> bool:
    """Whether ``x`` is a ``scipy.sparse`` matrix or array."""
    return sp.issparse(x)


def row_sum(x: Matrix) -> np.ndarray:
    """The sum of each row of ``x`` as a 1-D float array."""
    return np.asarray(x.sum(axis=1), dtype=float).ravel()


def multiply(x: Matrix, y: Matrix) -> Matrix:
    """The elementwise product of two matrices of the same form and shape."""
    return x.multiply(y) if is_sparse(x) else x * y


def zeros(shape: tuple[int, int], sparse: bool) -> Matrix:
    """An all-zero float matrix of ``shape`` in the requested form."""
    return sp.csr_array(shape, dtype=float) if sparse else np.zeros(shape)


def column(values: np.ndarray, sparse: bool) -> Matrix:
    """The 1-D ``values`` as a one-column matrix in the requested form."""
    col = np.asarray(values, dtype=float)[:, None]
    return sp.csr_array(col) if sparse else col


def block(blocks: Sequence[Sequence[Matrix]], sparse: bool) -> Matrix:
    """Assemble a matrix from a nested list of blocks (as ``np.block`` does)."""
    if sparse:
        return sp.block_array(blocks, format="csr", dtype=float)
    return np.block([list(row) for row in blocks])
