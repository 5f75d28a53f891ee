"""Sparse linear solves with an exact adjoint gradient (issue #5).

The systems of the tabular objectives, (I − γP_π)x = b, have one row per state and one
nonzero per stored transition. :func:`sparse_solve` factorises A once with SuperLU and reuses
the factorisation for the adjoint system Aᵀλ = ∂L/∂x in the backward pass, so the gradient is
exact (to rounding) at the cost of a second triangular solve.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import torch

Tensor = torch.Tensor


class _SparseSolve(torch.autograd.Function):
    """x = A⁻¹b for A given as COO triplets (duplicates are summed)."""

    @staticmethod
    def forward(ctx, values: Tensor, b: Tensor, rows: np.ndarray, cols: np.ndarray, n: int):
        matrix = sp.csc_matrix((values.detach().numpy(), (rows, cols)), shape=(n, n))
        lu = spla.splu(matrix)
        x = lu.solve(b.detach().numpy())
        if not np.isfinite(x).all():
            raise torch.linalg.LinAlgError("sparse solve produced non-finite values")
        ctx.lu, ctx.rows, ctx.cols = lu, rows, cols
        ctx.x = x
        return torch.from_numpy(x)

    @staticmethod
    def backward(ctx, grad_x: Tensor):
        adjoint = ctx.lu.solve(grad_x.detach().numpy(), trans="T")
        grad_values = -adjoint[ctx.rows] * ctx.x[ctx.cols]
        return torch.from_numpy(grad_values), torch.from_numpy(adjoint), None, None, None


def sparse_solve(values: Tensor, b: Tensor, rows: np.ndarray, cols: np.ndarray) -> Tensor:
    """Solve A x = b, A[rows[k], cols[k]] += values[k], differentiable in ``values`` and ``b``.

    Raises ``torch.linalg.LinAlgError`` when A is singular, like ``torch.linalg.solve``.
    """
    try:
        return _SparseSolve.apply(values, b, rows, cols, len(b))
    except RuntimeError as error:  # SuperLU reports a singular factor as RuntimeError
        if isinstance(error, torch.linalg.LinAlgError):
            raise
        raise torch.linalg.LinAlgError(str(error)) from error
