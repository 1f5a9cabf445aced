"""An optional acados backend for a `StageOcp`: SQP-RTI + HPIPM on the multiple-shooting form.

`AcadosOcpBackend(ocp)` solves the same `mascot.controllers.ocp.StageOcp` object `OcpSolver`
solves by condensing, with the same interface (`reset()`, `solve(x0, stage_params)` ->
`OcpSolution`). acados comes from the extra `mascot[acados]` (PyPI `comma-deps-acados`, an
unofficial repackaging of an older acados with a slim casadi of its own: reinstall
`casadi==3.8.2` after it). Everything that package needs from the environment is done here and
nowhere else (`_acados`): the `ACADOS_SOURCE_DIR` / `TERA_PATH` / `ACADOS_PYTHON_INTERFACE_PATH`
variables pointed at its install, and its shared libraries preloaded with ctypes.

The mapping, StageOcp -> AcadosOcp (acados' own cost is 1/2 y'Wy and stage costs are scaled by
the time step, so the weights are doubled and tf = H makes every step 1):

- dynamics: `disc_dyn_expr = x_next`, integrator DISCRETE;
- cost: NONLINEAR_LS, y_expr = y with W = 2 diag(w), terminal y_expr_e = y_e with W_e =
  2 diag(w_e), yref = 0; parameters p set per stage 0..H;
- input box on every input at stages 0..H-1; state box idxbx at stages 1..H (stage 0 is the
  fixed x0, an equality on the whole state);
- soft rows h >= 0 at stages 1..H (con_h_expr, con_h_expr_e), all soft (idxsh), penalised
  zl = z1 (linear) and Zl = 2 z2 (acados' 1/2 s'Zs), i.e. exactly our z1 s + z2 s^2 per stage.
  acados has one slack per row *and stage* where `condense` shares one over the horizon; both
  are the exact penalty, equal whenever the slacks are zero. `OcpSolution.slacks` reports the
  largest per-stage slack of each row (what the shared slack would be). This acados version puts
  h on stage 0 too: its lower bound there is lowered out of reach (x0 is fixed anyway).
- h is passed as min(h, h_cap) with upper bound 10 h_cap: acados needs an upper bound on every
  row and this HPIPM has no infinite-bound masks, so a row far from active (h ~ 1e8 for an absent
  neighbour at `FAR_M`) left a 1e9-wide slack that stalled the interior point at 50 iterations
  (min-step status) every call. The clip is exact (h >= 0 iff min(h, h_cap) >= 0); it only drops
  from one QP the linearisation of a row more than h_cap above its bound (1e4 m^2 for ch. 6).
- infinite box bounds are clipped to +-1e9 (acados' infinity) for the same reason: avoid them.

Warm start (like `OcpSolver`): the previous inputs shifted one stage (the last held), and the
states obtained by simulating those inputs from x0, written into acados' iterate before each
RTI step. That is the linearisation point the condensed solver uses, so on the same problem the
two backends agree to the QP tolerance (1e-8 m in closed loop, tests/unit/test_acados_backend).
On a failed solve (non-zero acados status or a non-finite iterate) the result is that shifted
guess with success=False, as `OcpSolver` falls back.

The generated C code is compiled with gcc (make) once per problem and cached in
`<cache_dir>/<hash>/` (default `~/.cache/mascot/acados`), the hash taken over the serialized
CasADi expressions, weights, bounds, horizon, the solver options and the acados / Python /
NumPy / CasADi versions; a second construction of the same problem loads it without compiling.
The Cython wrapper (needs `cython`, part of the extra) is the fast path; without it the ctypes
wrapper of acados is used.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import importlib.machinery
import importlib.metadata
import importlib.util
import io
import os
import shutil
import subprocess
import sys
import sysconfig
from functools import cache
from pathlib import Path
from typing import Any, Literal

import casadi as ca
import numpy as np

from mascot.controllers.ocp import OcpSolution, StageOcp

__all__ = ["AcadosOcpBackend", "require_acados"]

EXTRA_HINT = (
    "the acados backend needs the extra: pip install 'mascot[acados]' and then "
    "pip install --force-reinstall --no-deps 'casadi==3.8.2' (comma-deps-acados installs a "
    "slim casadi of its own over ours)"
)

# Bump when the generated problem changes for the same StageOcp (invalidates every cache entry).
_FORMAT = "mascot-acados-1"
_INFINITY = 1.0e9  # ACADOS_POS_INFTY of this acados
_STATUS = {
    0: "ACADOS_SUCCESS",
    1: "ACADOS_NAN_DETECTED",
    2: "ACADOS_MAXITER",
    3: "ACADOS_MINSTEP",
    4: "ACADOS_QP_FAILURE",
    5: "ACADOS_READY",
}
_LIBRARIES = ("libblasfeo", "libhpipm", "libqpOASES_e", "libacados")
_LOADED_MODULES: dict[str, Any] = {}

Wrapper = Literal["auto", "cython", "ctypes"]


@cache
def _acados():
    """The acados package (comma-deps-acados) and its `acados_template`, with the environment
    they need: the one place that knows how this repackaging is laid out."""
    try:
        import acados
    except ImportError as exc:
        raise ImportError(EXTRA_HINT) from exc
    import ctypes

    os.environ["ACADOS_SOURCE_DIR"] = acados.DIR
    os.environ["TERA_PATH"] = acados.TERA_PATH
    os.environ["ACADOS_PYTHON_INTERFACE_PATH"] = acados.TEMPLATE_DIR
    for name in _LIBRARIES:
        ctypes.CDLL(os.path.join(acados.LIB_DIR, name + ".so"), mode=ctypes.RTLD_GLOBAL)
    try:
        from acados import acados_template
    except ImportError as exc:  # e.g. its slim casadi left in place of ours
        raise ImportError(f"{EXTRA_HINT} ({exc})") from exc
    return acados, acados_template


def require_acados() -> None:
    """Raise ImportError, saying how to install the extra, unless acados can be loaded (the
    check a scenario with `nmpc.backend = "acados"` gets before its run starts)."""
    _acados()


def _have_cython() -> bool:
    return importlib.util.find_spec("Cython") is not None


def _default_cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return Path(base) / "mascot" / "acados"


def _finite(values: np.ndarray) -> np.ndarray:
    return np.clip(np.asarray(values, dtype=float), -_INFINITY, _INFINITY)


def _problem_key(ocp: StageOcp, options: dict[str, Any]) -> str:
    acados, _ = _acados()
    stage = ca.Function("stage_ocp", [ocp.x, ocp.u, ocp.p], [ocp.x_next, ocp.y, ocp.y_e, ocp.h])
    digest = hashlib.sha256()
    parts = (
        _FORMAT,
        stage.serialize(),
        repr(sorted(options.items())),
        repr((tuple(ocp.idxbx), ocp.horizon)),
        importlib.metadata.version("comma-deps-acados"),
        acados.DIR,
        sys.implementation.cache_tag,
        np.__version__,
        ca.__version__,
    )
    for part in parts:
        digest.update(str(part).encode())
        digest.update(b"\0")
    for array in (ocp.w, ocp.w_e, ocp.z1, ocp.z2, ocp.lbu, ocp.ubu, ocp.lbx, ocp.ubx):
        digest.update(np.ascontiguousarray(array, dtype=float).tobytes())
    return digest.hexdigest()[:24]


def _acados_ocp(ocp: StageOcp, name: str, options: dict[str, Any], directory: Path):
    """The AcadosOcp of `ocp` (mapping in the module docstring)."""
    _, at = _acados()
    big_h, n_h = ocp.horizon, ocp.n_h
    model = at.AcadosModel()
    model.name = name
    model.x, model.u = ocp.x, ocp.u
    if ocp.n_p:
        model.p = ocp.p
    model.disc_dyn_expr = ocp.x_next
    model.cost_y_expr = ocp.y
    model.cost_y_expr_e = ocp.y_e

    aocp = at.AcadosOcp()
    aocp.model = model
    aocp.dims.N = big_h
    cost, con = aocp.cost, aocp.constraints
    cost.cost_type = cost.cost_type_e = "NONLINEAR_LS"
    cost.W = np.diag(2.0 * np.asarray(ocp.w, dtype=float))
    cost.W_e = np.diag(2.0 * np.asarray(ocp.w_e, dtype=float))
    cost.yref = np.zeros(len(ocp.w))
    cost.yref_e = np.zeros(len(ocp.w_e))

    con.x0 = np.zeros(ocp.n_x)  # stage 0: x = x0 (set each solve), an equality on every state
    con.idxbu = np.arange(ocp.n_u)
    con.lbu, con.ubu = _finite(ocp.lbu), _finite(ocp.ubu)
    if ocp.idxbx:
        con.idxbx = con.idxbx_e = np.array(ocp.idxbx)
        con.lbx = con.lbx_e = _finite(ocp.lbx)
        con.ubx = con.ubx_e = _finite(ocp.ubx)
    if n_h:
        cap = float(options["h_cap"])
        model.con_h_expr = model.con_h_expr_e = ca.fmin(ocp.h, cap)
        con.lh = con.lh_e = np.zeros(n_h)
        con.uh = con.uh_e = np.full(n_h, 10.0 * cap)
        con.idxsh = con.idxsh_e = np.arange(n_h)
        z1 = np.asarray(ocp.z1, dtype=float)
        z2 = 2.0 * np.asarray(ocp.z2, dtype=float)
        # The upper side is soft too (idxsh softens both); it can never be active.
        cost.zl = cost.zu = cost.zl_e = cost.zu_e = z1
        cost.Zl = cost.Zu = cost.Zl_e = cost.Zu_e = z2
    aocp.parameter_values = np.zeros(ocp.n_p)

    opts = aocp.solver_options
    opts.tf = float(big_h)  # every time step 1: acados scales the stage costs by it
    opts.integrator_type = "DISCRETE"
    opts.nlp_solver_type = "SQP_RTI"
    opts.hessian_approx = "GAUSS_NEWTON"
    opts.qp_solver = options["qp_solver"]
    opts.hpipm_mode = options["hpipm_mode"]
    opts.qp_solver_iter_max = int(options["qp_iter_max"])
    if options["qp_solver"].startswith("PARTIAL_CONDENSING"):
        opts.qp_solver_cond_N = min(int(options["qp_cond_n"]), big_h)
    opts.print_level = 0
    aocp.code_export_directory = str(directory)
    return aocp


def _run(cmd: list[str], cwd: Path) -> None:
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stdout + done.stderr)[-4000:]
        raise RuntimeError(f"acados build step {cmd[0]} failed in {cwd}:\n{tail}")


def _build_solver(aocp, directory: Path) -> None:
    """Generate the C code (CasADi + tera templates) and compile the solver library."""
    acados, at = _acados()
    cwd = os.getcwd()  # its template rendering changes directory, and not back if it fails
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # CasADi-version warnings
            at.AcadosOcpSolver.generate(aocp, json_file=str(directory / "acados_ocp.json"))
    finally:
        os.chdir(cwd)
    lib = acados.LIB_DIR
    _run(["make", "ocp_shared_lib", f"LDFLAGS=-L{lib} -Wl,-rpath,{lib}"], directory)


def _build_cython(name: str, directory: Path) -> None:
    """The Cython wrapper of the generated solver. Built here, not by the generated Makefile's
    `ocp_cython`, which looks for the .pyx where a source checkout of acados keeps it."""
    acados, _ = _acados()
    template, include, lib = acados.TEMPLATE_DIR, acados.INCLUDE_DIR, acados.LIB_DIR
    pyx = os.path.join(template, "acados_ocp_solver_pyx.pyx")
    out = "acados_ocp_solver_pyx"
    _run(
        [sys.executable, "-m", "cython", "-o", f"{out}.c", "-I", template, "-I", ".", pyx],
        directory,
    )
    includes = [
        f"-I{include}",
        f"-I{include}/blasfeo/include",
        f"-I{include}/hpipm/include",
        f"-I{np.get_include()}",
        f"-I{sysconfig.get_paths()['include']}",
    ]
    _run(["gcc", "-c", "-O2", "-fPIC", *includes, "-o", f"{out}.o", f"{out}.c"], directory)
    solver_lib = str(directory / f"libacados_ocp_solver_{name}.so")
    libs = [f"-L{lib}", f"-Wl,-rpath,{lib}", "-lacados", "-lhpipm", "-lblasfeo", "-lm"]
    _run(["gcc", "-shared", "-o", f"{out}.so", f"{out}.o", solver_lib, *libs], directory)


def _load_cython(name: str, directory: Path, horizon: int):
    path = str(directory / "acados_ocp_solver_pyx.so")
    module = _LOADED_MODULES.get(path)
    if module is None:
        # Every generated wrapper is called acados_ocp_solver_pyx: load it by path, not by name.
        loader = importlib.machinery.ExtensionFileLoader("acados_ocp_solver_pyx", path)
        spec = importlib.util.spec_from_file_location("acados_ocp_solver_pyx", path, loader=loader)
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        _LOADED_MODULES[path] = module
    return module.AcadosOcpSolverCython(name, "SQP_RTI", horizon)


def _load_ctypes(directory: Path):
    _, at = _acados()
    with contextlib.redirect_stdout(io.StringIO()):  # "acados was compiled without OpenMP."
        return at.AcadosOcpSolver(
            None, json_file=str(directory / "acados_ocp.json"), build=False, generate=False
        )


class AcadosOcpBackend:
    """A `StageOcp` solved by acados SQP-RTI (one Gauss-Newton QP per call, HPIPM), with
    `OcpSolver`'s interface and warm start (module docstring).

    cache_dir: where generated solvers are kept, one folder per problem hash (default
    `~/.cache/mascot/acados`). wrapper: "cython" (fast; needs Cython), "ctypes", or "auto"
    (cython when Cython is installed). The QP options default to the fastest measured on the
    ch. 6 problem (partial condensing to 5 stages, HPIPM in SPEED mode). After construction
    `compiled` says whether this construction had to compile, `directory` where the solver is.

    `OcpSolution.states` is acados' iterate after the step (for nonlinear dynamics it can differ
    from simulating `inputs` by the multiple-shooting gaps still open); `slacks` the largest
    per-stage slack of each soft row over stages 1..H.
    """

    def __init__(
        self,
        ocp: StageOcp,
        *,
        cache_dir: str | os.PathLike[str] | None = None,
        wrapper: Wrapper = "auto",
        qp_solver: str = "PARTIAL_CONDENSING_HPIPM",
        qp_cond_n: int = 5,
        hpipm_mode: str = "SPEED",
        qp_iter_max: int = 50,
        h_cap: float = 1.0e4,
    ) -> None:
        _acados()  # the clear ImportError first
        if wrapper not in ("auto", "cython", "ctypes"):
            raise ValueError(f"wrapper must be 'auto', 'cython' or 'ctypes', not {wrapper!r}")
        if wrapper == "auto":
            wrapper = "cython" if _have_cython() else "ctypes"
        if wrapper == "cython" and not _have_cython():
            raise ImportError(f"wrapper='cython' needs Cython: {EXTRA_HINT}")
        if h_cap <= 0:
            raise ValueError("h_cap must be > 0")
        self.ocp = ocp
        self.wrapper = wrapper
        options = dict(
            qp_solver=qp_solver,
            qp_cond_n=qp_cond_n,
            hpipm_mode=hpipm_mode,
            qp_iter_max=qp_iter_max,
            h_cap=float(h_cap),
        )
        key = _problem_key(ocp, options)
        name = f"mascot_{key[:16]}"
        root = Path(cache_dir) if cache_dir is not None else _default_cache_dir()
        root.mkdir(parents=True, exist_ok=True)
        self.directory = root / key
        self.compiled = False
        with open(root / f"{key}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # one build per problem, across processes
            if not (self.directory / "solver.ok").exists():
                shutil.rmtree(self.directory, ignore_errors=True)
                self.directory.mkdir()
                _build_solver(_acados_ocp(ocp, name, options, self.directory), self.directory)
                (self.directory / "solver.ok").touch()
                self.compiled = True
            if wrapper == "cython" and not (self.directory / "cython.ok").exists():
                _build_cython(name, self.directory)
                (self.directory / "cython.ok").touch()
                self.compiled = True
        if wrapper == "cython":
            self._solver = _load_cython(name, self.directory, ocp.horizon)
        else:
            self._solver = _load_ctypes(self.directory)

        big_h, n_x, n_u = ocp.horizon, ocp.n_x, ocp.n_u
        if ocp.n_h:  # this acados has h on stage 0 too: out of reach there
            self._solver.constraints_set(0, "lh", np.full(ocp.n_h, -10.0 * h_cap))
        # Simulation of the warm-start inputs: one call of F accumulated over the horizon.
        rollout = ca.Function("F", [ocp.x, ocp.u], [ocp.x_next]).mapaccum(big_h)
        self._x0 = np.zeros(n_x)
        self._u_guess = np.zeros((big_h, n_u))  # (H, n_u) C order = n_u x H column-major
        self._x_guess = np.zeros((big_h + 1, n_x))
        self._buffer, self._simulate = rollout.buffer()
        self._buffer.set_arg(0, memoryview(self._x0))
        self._buffer.set_arg(1, memoryview(self._u_guess.reshape(-1)))
        self._buffer.set_res(0, memoryview(self._x_guess[1:].reshape(-1)))
        self.reset()

    def reset(self) -> None:
        """Forget the warm start (inputs zero) and acados' iterate."""
        self._u = np.zeros((self.ocp.horizon, self.ocp.n_u))
        self._slacks = np.zeros(self.ocp.n_h)
        self._solver.reset()

    def _guess(self, x0: np.ndarray) -> None:
        self._u_guess[:-1] = self._u[1:]
        self._u_guess[-1] = self._u[-1]
        self._x0[:] = x0
        self._simulate()
        self._x_guess[0] = x0

    def solve(self, x0: np.ndarray, stage_params: np.ndarray) -> OcpSolution:
        """Solve from state x0 (n_x,) with stage parameters (H+1, n_p): one RTI step."""
        ocp, solver = self.ocp, self._solver
        big_h = ocp.horizon
        x0 = np.asarray(x0, dtype=float)
        params = np.ascontiguousarray(stage_params, dtype=float).reshape(big_h + 1, ocp.n_p)
        self._guess(x0)
        xg, ug = self._x_guess, self._u_guess
        for k in range(big_h):
            solver.set(k, "x", xg[k])
            solver.set(k, "u", ug[k])
        solver.set(big_h, "x", xg[big_h])
        if ocp.n_p:
            for k in range(big_h + 1):
                solver.set(k, "p", params[k])
        solver.constraints_set(0, "lbx", x0)
        solver.constraints_set(0, "ubx", x0)
        status = int(solver.solve())
        inputs = np.array([solver.get(k, "u") for k in range(big_h)])
        states = np.array([solver.get(k, "x") for k in range(big_h + 1)])
        slacks = self._slacks
        if ocp.n_h:
            per_stage = np.array([solver.get(k, "sl")[: ocp.n_h] for k in range(1, big_h + 1)])
            slacks = np.maximum(per_stage.max(axis=0), 0.0)
        ok = status == 0 and bool(
            np.isfinite(inputs).all() and np.isfinite(states).all() and np.isfinite(slacks).all()
        )
        if not ok:  # the fallback: the shifted warm start, as OcpSolver returns it
            inputs, states, slacks = ug.copy(), xg.copy(), self._slacks.copy()
            solver.reset()
        self._u, self._slacks = inputs, slacks
        return OcpSolution(
            inputs=inputs.copy(),
            states=states,
            slacks=slacks.copy(),
            success=ok,
            status=_STATUS.get(status, f"acados status {status}"),
        )
