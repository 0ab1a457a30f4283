"""Polynomial force expansions: a table of named derivatives evaluated on whole batches of states.

A force expansion such as ``X' = Xvv v'^2 + Xvr v' r' + Xrr r'^2 + ...`` is a list of monomials
in a few non-dimensional state variables with one coefficient each. :class:`Polynomial` parses the
canonical derivative names of ``docs/conventions.md`` (:func:`pmmkit.conventions.parse_name`), keeps
the exponent of each variable for each term and evaluates X', Y', N' for a batch of states at
once (batch axis first). Coefficients may be shared by the whole batch (shape ``(n_terms,)``) or
differ per batch member (shape ``(n_members, n_terms)``), which is how Monte Carlo and parameter
sweeps run many models in one pass.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from pmmkit.conventions import parse_name
from pmmkit.errors import InputError
from pmmkit.fitting._rows import _MNK, matmul_cols

__all__ = ["Polynomial"]

_SCALAR_CODE: dict[str, object] = {}  # source of Polynomial.scalar -> compiled code


#: Largest magnitude of a (non-dimensional) coefficient: published prime derivatives are below
#: ~10; anything near this is a unit or scale error, and larger values overflow the forces.
MAX_COEFFICIENT = 1e6


class Polynomial:
    """Polynomial expansions of X', Y', N' in the state variables ``variables``.

    Parameters
    ----------
    coefficients : mapping
        Derivative name -> value (float, or array of shape ``(n_members,)`` for a batch). Names are
        canonicalised; constant terms (``X0``, ``Y0u``) are allowed.
    variables : sequence of str
        The state symbols allowed in the terms, e.g. ``("u", "v", "r", "d")`` (Abkowitz) or
        ``("v", "r")`` (MMG hull). ``"dot"`` terms are never allowed here: they belong to the
        mass matrix.
    where : str
        Context for error messages (model file key).

    Raises
    ------
    InputError
        A name that does not parse, a term with a state outside ``variables``, a duplicate.
    """

    def __init__(self, coefficients: Mapping[str, object], variables: Sequence[str],
                 where: str = "derivatives"):
        self.variables = tuple(variables)
        names: list[str] = []
        forces: list[str] = []
        exps: list[list[int]] = []
        values: list[np.ndarray] = []
        for raw, val in coefficients.items():
            try:
                term = parse_name(str(raw))
            except InputError as exc:
                raise InputError(exc.reason, key=f"{where}.{raw}") from None
            if term.force not in ("X", "Y", "N"):
                raise InputError(f"{raw!r} is a {term.force} derivative; a 3-DOF model takes X, Y "
                                 "and N derivatives only", key=f"{where}.{raw}")
            bad = [s for s in term.states if s not in self.variables]
            if bad:
                raise InputError(
                    f"derivative {raw!r} multiplies {bad[0]!r}, which this model does not "
                    f"expand in (allowed: {', '.join(self.variables)})", key=f"{where}.{raw}")
            if term.name in names:
                raise InputError(f"derivative {term.name!r} given twice (as {raw!r})",
                                 key=f"{where}.{raw}")
            names.append(term.name)
            forces.append(term.force)
            exps.append([term.states.count(s) for s in self.variables])
            a = np.asarray(val, dtype=float)
            if not np.all(np.isfinite(a)) or np.any(np.abs(a) > MAX_COEFFICIENT):
                raise InputError(f"{raw} = {a.tolist()} is not a manoeuvring coefficient: a finite "
                                 f"number of magnitude at most {MAX_COEFFICIENT:g} is expected "
                                 "(prime system; a unit or scale error?)", key=f"{where}.{raw}")
            values.append(a)
        self.names = tuple(names)
        self.forces = tuple(forces)
        self.exponents = np.array(exps, dtype=int).reshape(len(names), len(self.variables))
        self.max_power = int(self.exponents.max(initial=0))
        shapes = {v.shape for v in values}
        batch = {s[0] for s in shapes if s}
        if any(len(s) > 1 for s in shapes) or len(batch) > 1:
            raise InputError("derivative values must be numbers or 1-D arrays of one common "
                             "batch length", key=where)
        self.batch_size = batch.pop() if batch else None
        if self.batch_size is None:
            self._coef = np.array([float(v) for v in values])  # (n_terms,)
        else:
            self._coef = np.stack([np.broadcast_to(v, (self.batch_size,)) for v in values],
                                  axis=-1) if values else np.zeros((self.batch_size, 0))
        # Per force: the rows of the term table, for a matrix product per force.
        self._rows = {f: np.array([i for i, g in enumerate(forces) if g == f], dtype=int)
                      for f in ("X", "Y", "N")}
        # For evaluate: exponent tuples, and the coefficients as floats or contiguous rows.
        # For evaluate: exponent tuples, and each coefficient as a float or, when it differs
        # per member, a contiguous (n_members,) array (a float times an array is the cheaper
        # product).
        self._exps = [tuple(int(e) for e in row) for row in self.exponents]
        self._term_coef = [float(v) if v.ndim == 0 else np.ascontiguousarray(
            np.broadcast_to(v, (self.batch_size,)), dtype=float) for v in values]
        self._evaluate_plan = self._plan()
        # the columns matmul_cols takes in one block for the (3, rows) coefficient matrix
        self._one_block = max(256, _MNK // max(3 * len(self._evaluate_plan[0]), 1))

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def value(self, name: str, default: float = 0.0):
        """Coefficient of ``name`` (canonical), or ``default`` when absent."""
        if name not in self.names:
            return default
        i = self.names.index(name)
        return self._coef[..., i]

    def as_dict(self) -> dict[str, object]:
        """Canonical name -> coefficient (float or array)."""
        return {n: (float(self._coef[i]) if self._coef.ndim == 1 else self._coef[:, i].copy())
                for i, n in enumerate(self.names)}

    def scalar(self, member: int | None = None):
        """A function of Python floats ``f(*states) -> (X', Y', N')`` for one batch member.

        The same expansion as :meth:`evaluate`, for single runs where array overheads dominate.
        The function is generated from the term table as one line per force, e.g.
        ``Y = c[4]*s0 + c[5]*s1 + c[6]*s0*s0*s0 ...`` (source in ``f.source``, coefficients in
        the tuple ``c``): a loop over terms in Python costs ~4 us per call, the generated sums
        ~0.5 us (the MMG hull), which is most of a single run's time.
        """
        coef = self._coef if self._coef.ndim == 1 else self._coef[member or 0]
        args = [f"s{j}" for j in range(len(self.variables))]

        def term(i):
            factors = [f"c[{i}]"] + [a for a, e in zip(args, self.exponents[i]) for _ in range(e)]
            return "*".join(factors)
        lines = [f"def f({', '.join(args)}, c=c):"]
        for force in ("X", "Y", "N"):
            expr = " + ".join(term(i) for i in self._rows[force]) or "0.0"
            lines.append(f"    {force} = {expr}")
        lines.append("    return X, Y, N")
        source = "\n".join(lines) + "\n"
        code = _SCALAR_CODE.get(source)
        if code is None:  # compiled once per term table
            code = _SCALAR_CODE[source] = compile(source, "<pmmkit Polynomial.scalar>", "exec")
        namespace = {"c": tuple(float(x) for x in coef)}
        exec(code, namespace)  # the source holds only indices and argument names
        f = namespace["f"]
        f.source = source
        return f

    def _plan(self):
        """How :meth:`evaluate` builds its monomial rows and which coefficients it multiplies.

        Rows: every distinct non-constant monomial of the table, plus any lower one it is
        built from, each the product of an earlier row and one variable (``(j, None)``: the
        variable j itself). Shared coefficients form a (3, rows) matrix; per-member ones and
        constants are listed apart.
        """
        exps = {ex for ex in self._exps if any(ex)}
        todo = sorted(exps, key=lambda ex: (sum(ex), ex))
        rows: list[tuple] = []
        steps: list[tuple] = []
        k = 0
        while k < len(todo):
            ex = todo[k]
            j = next(j for j, e in enumerate(ex) if e)
            parent = tuple(e - (i == j) for i, e in enumerate(ex))
            if any(parent) and parent not in todo:
                todo.insert(k, parent)  # build the lower monomial first
                continue
            rows.append(ex)
            steps.append((j, rows.index(parent) if any(parent) else None))
            k += 1
        C = np.zeros((3, len(rows)))
        member, const = [], []
        for i, (ex, force) in enumerate(zip(self._exps, self.forces)):
            f = "XYN".index(force)
            c = self._term_coef[i]
            if not any(ex):
                # a 0-d array: a cheaper operand for a small array than a Python float
                const.append((f, np.array(c, dtype=float)))
            elif isinstance(c, float):
                C[f, rows.index(ex)] += c
            else:
                member.append((f, rows.index(ex), c))
        return steps, C, member, const

    def evaluate(self, states: Sequence[np.ndarray], idx=None) -> tuple[np.ndarray, ...]:
        """X', Y', N' for a batch of states: the rows of :meth:`evaluate_rows`."""
        out = self.evaluate_rows(states, idx)
        return out[0], out[1], out[2]

    def evaluate_rows(self, states: Sequence[np.ndarray], idx=None) -> np.ndarray:
        """X', Y', N' for a batch of states.

        Parameters
        ----------
        states : sequence of ndarray
            One array of shape ``(n,)`` per variable, in the order of ``variables`` (already
            non-dimensional).
        idx : index array, optional
            Which batch members the ``n`` states belong to, for per-member coefficients
            (``None``: all members, in order).

        Returns
        -------
        ndarray (3, n)
            X', Y', N' (a new array, the caller's to scale in place).

        Notes
        -----
        Each distinct monomial (``v'^2 r'`` ...) is one row of an (rows, n) array, made by one
        multiplication of a lower row by a variable, in place; the shared coefficients give
        X', Y', N' as one matrix product (single-threaded blocks, :mod:`pmmkit.fitting._rows`), the
        coefficients that differ per member and the constants are added to it. Four times
        fewer array operations than a product and a sum per term (the MMG hull).
        """
        steps, C, member, const = self._evaluate_plan
        n = np.shape(states[0])[0]
        if not steps:
            out = np.zeros((3, n))
        else:
            M = np.empty((len(steps), n))
            for k, (j, parent) in enumerate(steps):
                if parent is None:
                    M[k] = states[j]
                else:
                    np.multiply(M[parent], states[j], out=M[k])
            # one block of columns (every small batch): the product matmul_cols would take
            out = C @ M if n <= self._one_block else matmul_cols(C, M)
        for f, k, c in member:
            out[f] += (c if idx is None else c[idx]) * M[k]
        for f, c in const:
            out[f] += c if c.ndim == 0 or idx is None else c[idx]
        return out
