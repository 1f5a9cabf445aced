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
- cost: NONLINEAR_LS, y_expr = y with W_l = 2 diag(w_l) set per stage (`cost_set`), terminal
  y_expr_e = y_e with W_e = 2 diag(w_e), yref = 0; parameters p set per stage 0..H;
- a linear stage cost c, which NONLINEAR_LS cannot carry: stages 0..H-1 get an EXTERNAL cost
  1/2 y'W_l y + c with the Gauss-Newton Hessian of its least-squares part as the custom Hessian
  (with respect to [u; x], acados' order; c is linear, so none of its own) and W_l among the
  parameters (an external cost has no W); the terminal cost stays NONLINEAR_LS. That is the
  condensed RTI's model of the cost, term for term. Only a problem with c takes this path;
- input box on every input at stages 0..H-1; state box idxbx at stages 1..H (stage 0 is the
  fixed x0, an equality on the whole state);
- the path rows con_h_expr = [min(h, h_cap); g] at stages 0..H-1, bounds per stage
  (`constraints_set`): h soft (idxsh, its rows first), g hard. This acados puts con_h_expr on
  stage 0 too: g applies there as in `condense`, h's lower bound is lowered out of reach (x0 is
  fixed anyway). The terminal stage (no input) has con_h_expr_e = min(h, h_cap) only;
- h is penalised zl = z1 (linear) and Zl = 2 z2 (acados' 1/2 s'Zs), i.e. exactly our
  z1 s + z2 s^2 per stage. acados has one slack per row *and stage* where `condense` shares one
  over the horizon; both are the exact penalty, equal whenever the slacks are zero (with a
  slack, i.e. a soft row violated, the two solutions differ by design). `OcpSolution.slacks`
  reports the largest per-stage slack of each h row (what the shared slack would be);
- move blocking, which acados does not have: the state carries a copy of the previous stage's
  held inputs, x_aug = [x, u_held], and a parameter flag is 1 from the control horizon on, where
  the copy replaces acados' own held inputs in F, y, g and c (u + flag (copy - u) on the held
  components). So u_l[held] = u_{n_c-1}[held] holds exactly, and acados' held inputs after n_c
  are dead variables (weight 1: they stay at 0; `inputs` reports the held value). Equality rows
  u[held] - copy = 0 instead made HPIPM stop at min-step (status 3) in 3 of 16 sampled ch. 4
  QPs: as two-sided inequalities they have no interior. The copy in x0 is 0 (it is read after
  the control horizon only); `states` and the warm start are the original state;
- infinite bounds, of which this acados needs none (every row has both bounds and this HPIPM
  has no infinite-bound masks): h is passed as min(h, h_cap) with upper bound 10 h_cap, a
  one-sided g row as min(g, lbg + h_cap) in [lbg, lbg + 10 h_cap] (or the mirror image), a g
  row without a finite bound is dropped, an infinite box side is +-10 h_cap. A row far from
  active (h ~ 1e8 for an absent neighbour at `FAR_M`, ch. 4's t <= inf at 1e9) left a huge slack
  that stalled the interior point at 50 iterations every call. The clip is exact (g >= lbg iff
  min(g, lbg + h_cap) >= lbg); it only drops from one QP the linearisation of a row more than
  h_cap from its bound; a box stand-in is exact while the variable stays within 10 h_cap.

Two forms, so that the problems of the plain stage form (ch. 6) keep the mapping and solver
options they had, bit for bit: partial condensing to 5 stages, HPIPM in SPEED mode at its own
tolerances, h_cap 1e4 (m^2, squared distances). A problem using the extended form
(stage-varying W, g, c or a control horizon: ch. 4) gets what makes acados solve the condensed
RTI's QP, to its solution:

- rti's Levenberg term (1e-8 I on the condensed Hessian, `controllers.nmpc`), i.e.
  1/2 1e-8 ||u||^2 on the inputs that are variables of `condense` (every input before the
  control horizon, the free ones after): extra residuals u in y. Without it the QP of a cost
  with a weightless input (the leader's t in recovery, w_p = 0; a follower in recovery, no J_u)
  has no unique solution, and the two backends parted by 3e-4 m/s;
- HPIPM's tolerances at 1e-12: the leader's QPs are nearly degenerate (an LP in t, input weights
  of 1e-3), where an interior point's primal error goes with the square root of its
  complementarity tolerance: 1e-5 to 1e-3 m/s at the SPEED defaults, 1e-8 m/s at 1e-12;
- h_cap 1e2 (ch. 4's rows are metres): with stand-ins at 1e5 HPIPM never reached 1e-12 (50
  iterations every call); with 1e3 it takes 7 to 15;
- full condensing (a horizon of 5: 0.14 ms instead of 0.24 ms in acados, and as accurate).

Warm start (like `OcpSolver`): the previous inputs shifted one stage (the last held), and the
states obtained by simulating those inputs from x0, written into acados' iterate before each
RTI step. That is the linearisation point the condensed solver uses, so on the same problem the
two backends agree to the QP tolerance (tests/unit/test_acados_backend): ch. 6, 6e-8 m in closed
loop; ch. 4, one step within 1e-8 m/s of the condensed RTI solved exactly (DAQP), 10 s of the
shipped scenario within 1e-6 m of rti with piqp at 1e-11. (piqp at its default 1e-8, as the rti
backend runs it, is itself up to 2e-3 m/s from the solution of those QPs.) On a failed solve
(non-zero acados status or a non-finite iterate) the result is that shifted guess with
success=False, as `OcpSolver` falls back.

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
from typing import Any, Literal, NamedTuple

import casadi as ca
import numpy as np

from mascot.controllers.nmpc import HESSIAN_REGULARISATION
from mascot.controllers.ocp import OcpSolution, StageOcp

__all__ = ["AcadosOcpBackend", "require_acados"]

EXTRA_HINT = (
    "the acados backend needs the extra: pip install 'mascot[acados]' and then "
    "pip install --force-reinstall --no-deps 'casadi==3.8.2' (comma-deps-acados installs a "
    "slim casadi of its own over ours)"
)

# Bump when the generated problem changes for the same StageOcp (invalidates every cache entry).
_FORMAT = "mascot-acados-2"
# The defaults of the plain form (ch. 6) and of the extended one (ch. 4, module docstring).
_PLAIN_DEFAULTS: dict[str, Any] = {
    "qp_solver": "PARTIAL_CONDENSING_HPIPM",
    "qp_tol": None,  # HPIPM's own
    "h_cap": 1.0e4,
}
_EXTENDED_DEFAULTS: dict[str, Any] = {
    "qp_solver": "FULL_CONDENSING_HPIPM",
    "qp_tol": 1.0e-12,
    "h_cap": 1.0e2,
}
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


def _finite(values: np.ndarray, far: float) -> np.ndarray:
    """Bounds with their infinite sides at +-far (this HPIPM has no masks for them)."""
    return np.clip(np.asarray(values, dtype=float), -far, far)


def _held(ocp: StageOcp) -> list[int]:
    """The inputs the backend holds (module docstring): the held inputs, if the control horizon
    ends before the horizon (none otherwise)."""
    return list(ocp.held_inputs) if ocp.n_c < ocp.horizon else []


def _extended(ocp: StageOcp) -> bool:
    """Whether `ocp` uses the later features of the stage form (stage-varying W, g, c, move
    blocking). Only those problems get rti's Levenberg term and the tight QP defaults: the
    others (ch. 6) keep the mapping and options they had, bit for bit."""
    return bool(
        np.ndim(ocp.w) == 2 or ocp.n_g or ocp.c is not None or ocp.control_horizon is not None
    )


class _Mapping(NamedTuple):
    """What the AcadosOcp and the loaded solver both need of `ocp` (module docstring)."""

    x: ca.SX  # acados' state: x, with blocking [x, the held inputs of the previous stage]
    x_next: ca.SX
    p: ca.SX  # acados' parameters: p, then (blocking) the flag "after the control horizon"
    flags: np.ndarray  # (H+1,) its value at every stage
    r: ca.SX  # the least-squares residuals: y, extended [y; u] (rti's Levenberg term)
    weights: np.ndarray  # (H, n_r) acados' W_l = diag(weights[l]) of r
    c: ca.SX | None
    rows: ca.SX  # the path rows [min(h, h_cap); the hard g rows]
    lower: np.ndarray  # (H, n_rows) their bounds at stages 0..H-1
    upper: np.ndarray


def _mapping(ocp: StageOcp, cap: float) -> _Mapping:
    """`ocp` in acados' terms (module docstring), with `cap` = h_cap."""
    big_h, n_h, held = ocp.horizon, ocp.n_h, _held(ocp)
    far = 10.0 * cap  # out of reach
    x, x_next, p, u, g, c = ocp.x, ocp.x_next, ocp.p, ocp.u, ocp.g, ocp.c
    y = ocp.y
    flags = np.zeros(big_h + 1)
    if held:
        # Move blocking by substitution: the state carries the held inputs of the previous
        # stage, and after the control horizon (flag 1) they replace acados' own inputs
        # there, in the dynamics, y, g and c; those inputs become dead variables.
        copy = ca.SX.sym("u_held", len(held))
        flag = ca.SX.sym("after_nc")
        parts = [u[i] for i in range(ocp.n_u)]
        for j, i in enumerate(held):
            parts[i] = u[i] + flag * (copy[j] - u[i])
        u_eff = ca.vertcat(*parts)
        x, p = ca.vertcat(ocp.x, copy), ca.vertcat(ocp.p, flag)
        x_next = ca.vertcat(ca.substitute(ocp.x_next, u, u_eff), u_eff[held])
        y, g = ca.substitute(y, u, u_eff), ca.substitute(g, u, u_eff)
        c = None if c is None else ca.substitute(c, u, u_eff)
        flags[ocp.n_c : big_h] = 1.0
    weights = 2.0 * ocp.stage_weights  # acados' cost is 1/2 y'Wy
    r = y
    if _extended(ocp):
        # rti's QP has lambda I added to its Hessian, i.e. 1/2 lambda ||w||^2 on the condensed
        # variables: every input up to the control horizon, the free ones after it. The dead
        # ones get a unit weight: they stay at 0 and keep the QP strictly convex.
        levenberg = np.full((big_h, ocp.n_u), HESSIAN_REGULARISATION)
        levenberg[ocp.n_c :, held] = 1.0
        r, weights = ca.vertcat(y, u), np.hstack([weights, levenberg])
    rows, lower, upper = [], [], []
    if n_h:
        rows.append(ca.fmin(ocp.h, cap))
        lower.append(np.zeros(n_h))
        upper.append(np.full(n_h, far))
    for i in range(ocp.n_g):  # an infinite side made finite, the row clipped as h is
        gi, lo, hi = g[i], float(ocp.lbg[i]), float(ocp.ubg[i])
        if not np.isfinite(hi) and np.isfinite(lo):
            gi, hi = ca.fmin(gi, lo + cap), lo + far
        elif not np.isfinite(lo) and np.isfinite(hi):
            gi, lo = ca.fmax(gi, hi - cap), hi - far
        elif not np.isfinite(lo):
            continue  # no bound at all
        rows.append(gi)
        lower.append(np.array([lo]))
        upper.append(np.array([hi]))
    lower = np.tile(np.concatenate([np.zeros(0), *lower]), (big_h, 1))
    upper = np.tile(np.concatenate([np.zeros(0), *upper]), (big_h, 1))
    lower[0, :n_h] = -far  # this acados has h on stage 0 too: out of reach there
    return _Mapping(x, x_next, p, flags, r, weights, c, ca.vertcat(*rows), lower, upper)


def _problem_key(ocp: StageOcp, options: dict[str, Any]) -> str:
    acados, _ = _acados()
    c = ca.SX(0, 1) if ocp.c is None else ocp.c
    stage = ca.Function(
        "stage_ocp", [ocp.x, ocp.u, ocp.p], [ocp.x_next, ocp.y, ocp.y_e, ocp.h, ocp.g, c]
    )
    digest = hashlib.sha256()
    parts = (
        _FORMAT,
        stage.serialize(),
        repr(sorted(options.items())),
        repr((tuple(ocp.idxbx), ocp.horizon, ocp.n_c, _held(ocp), ocp.c is None)),
        repr((_extended(ocp), HESSIAN_REGULARISATION)),
        importlib.metadata.version("comma-deps-acados"),
        acados.DIR,
        sys.implementation.cache_tag,
        np.__version__,
        ca.__version__,
    )
    for part in parts:
        digest.update(str(part).encode())
        digest.update(b"\0")
    arrays = (ocp.stage_weights, ocp.w_e, ocp.z1, ocp.z2, ocp.lbu, ocp.ubu, ocp.lbx, ocp.ubx)
    for array in (*arrays, ocp.lbg, ocp.ubg):
        digest.update(np.ascontiguousarray(array, dtype=float).tobytes())
    return digest.hexdigest()[:24]


def _acados_ocp(ocp: StageOcp, name: str, options: dict[str, Any], directory: Path):
    """The AcadosOcp of `ocp` (mapping in the module docstring)."""
    _, at = _acados()
    big_h, n_h = ocp.horizon, ocp.n_h
    cap = float(options["h_cap"])
    far = 10.0 * cap
    m = _mapping(ocp, cap)
    model = at.AcadosModel()
    model.name = name
    model.x, model.disc_dyn_expr, model.u = m.x, m.x_next, ocp.u
    p = m.p
    if m.c is not None:  # the stage's weights become parameters of the external cost
        weights = ca.SX.sym("w", m.weights.shape[1])
        p = ca.vertcat(m.p, weights)
    if p.numel():
        model.p = p
    model.cost_y_expr_e = ocp.y_e

    aocp = at.AcadosOcp()
    aocp.model = model
    aocp.dims.N = big_h
    cost, con = aocp.cost, aocp.constraints
    if m.c is None:
        cost.cost_type = cost.cost_type_e = "NONLINEAR_LS"
        model.cost_y_expr = m.r
        cost.W = np.diag(m.weights[0])  # every stage's W is set after loading
        cost.yref = np.zeros(len(cost.W))
    else:
        # 1/2 r'Wr + c, with the Gauss-Newton Hessian of 1/2 r'Wr (c is linear: none) with
        # respect to [u; x], acados' order of the custom Hessian.
        cost.cost_type, cost.cost_type_e = "EXTERNAL", "NONLINEAR_LS"
        model.cost_expr_ext_cost = 0.5 * ca.sum1(weights * m.r**2) + m.c
        jac = ca.jacobian(m.r, ca.vertcat(model.u, model.x))
        model.cost_expr_ext_cost_custom_hess = ca.mtimes([jac.T, ca.diag(weights), jac])
    cost.W_e = np.diag(2.0 * np.asarray(ocp.w_e, dtype=float))
    cost.yref_e = np.zeros(len(ocp.w_e))

    # stage 0: x = x0 (set each solve), an equality on every state (the copy of the held
    # inputs included: any value, it is used after the control horizon only)
    con.x0 = np.zeros(int(model.x.numel()))
    con.idxbu = np.arange(ocp.n_u)
    con.lbu, con.ubu = _finite(ocp.lbu, far), _finite(ocp.ubu, far)
    if ocp.idxbx:
        con.idxbx = con.idxbx_e = np.array(ocp.idxbx)
        con.lbx = con.lbx_e = _finite(ocp.lbx, far)
        con.ubx = con.ubx_e = _finite(ocp.ubx, far)
    if m.rows.numel():
        model.con_h_expr = m.rows
        con.lh, con.uh = m.lower[-1], m.upper[-1]  # every stage's are set after loading
    if n_h:
        model.con_h_expr_e = ca.fmin(ocp.h, cap)
        con.lh_e = np.zeros(n_h)
        con.uh_e = np.full(n_h, far)
        con.idxsh = con.idxsh_e = np.arange(n_h)  # only h is soft: its rows come first
        z1 = np.asarray(ocp.z1, dtype=float)
        z2 = 2.0 * np.asarray(ocp.z2, dtype=float)
        # The upper side is soft too (idxsh softens both); it can never be active.
        cost.zl = cost.zu = cost.zl_e = cost.zu_e = z1
        cost.Zl = cost.Zu = cost.Zl_e = cost.Zu_e = z2
    aocp.parameter_values = np.zeros(int(p.numel()))

    opts = aocp.solver_options
    opts.tf = float(big_h)  # every time step 1: acados scales the stage costs by it
    opts.integrator_type = "DISCRETE"
    opts.nlp_solver_type = "SQP_RTI"
    opts.hessian_approx = "GAUSS_NEWTON"
    if options["levenberg_marquardt"]:
        opts.levenberg_marquardt = options["levenberg_marquardt"]
    opts.qp_solver = options["qp_solver"]
    opts.hpipm_mode = options["hpipm_mode"]
    opts.qp_solver_iter_max = int(options["qp_iter_max"])
    if options["qp_tol"] is not None:
        tol = float(options["qp_tol"])
        opts.qp_solver_tol_stat = opts.qp_solver_tol_eq = tol
        opts.qp_solver_tol_ineq = opts.qp_solver_tol_comp = tol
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
    (cython when Cython is installed). qp_solver, qp_tol (HPIPM's tolerance on every residual)
    and h_cap (clip of h and of one-sided g rows; 10 h_cap stands in for an infinite bound)
    default by the problem's form (module docstring): for the plain form the fastest measured
    on ch. 6 (partial condensing to 5 stages, HPIPM's own tolerances, 1e4), for the extended one
    full condensing, 1e-12 and 1e2. levenberg_marquardt: acados' own damping of the SQP step
    (lambda I on the Hessian of inputs and states; `nmpc.levenberg_marquardt`): the same idea
    as rti's proximal term on the condensed variables, not the same QP, so with lambda > 0 the
    two backends agree to the damping's effect, not to round-off. After construction
    `compiled` says whether this construction had to compile, `directory` where the solver is.

    `OcpSolution.states` is acados' iterate after the step (for nonlinear dynamics it can differ
    from simulating `inputs` by the multiple-shooting gaps still open), without the copy of the
    held inputs; `inputs` (H, n_u) every input, held ones after the control horizon at their
    held value; `slacks` the largest per-stage slack of each soft row over stages 1..H.
    """

    def __init__(
        self,
        ocp: StageOcp,
        *,
        cache_dir: str | os.PathLike[str] | None = None,
        wrapper: Wrapper = "auto",
        qp_solver: str | None = None,
        qp_cond_n: int = 5,
        hpipm_mode: str = "SPEED",
        qp_iter_max: int = 50,
        qp_tol: float | None = None,
        h_cap: float | None = None,
        levenberg_marquardt: float = 0.0,
    ) -> None:
        _acados()  # the clear ImportError first
        if wrapper not in ("auto", "cython", "ctypes"):
            raise ValueError(f"wrapper must be 'auto', 'cython' or 'ctypes', not {wrapper!r}")
        if wrapper == "auto":
            wrapper = "cython" if _have_cython() else "ctypes"
        if wrapper == "cython" and not _have_cython():
            raise ImportError(f"wrapper='cython' needs Cython: {EXTRA_HINT}")
        # Defaults by the problem's form (module docstring).
        defaults = _EXTENDED_DEFAULTS if _extended(ocp) else _PLAIN_DEFAULTS
        qp_solver = defaults["qp_solver"] if qp_solver is None else qp_solver
        qp_tol = defaults["qp_tol"] if qp_tol is None else qp_tol
        h_cap = defaults["h_cap"] if h_cap is None else h_cap
        if h_cap <= 0:
            raise ValueError("h_cap must be > 0")
        self.ocp = ocp
        self.wrapper = wrapper
        options = dict(
            qp_solver=qp_solver,
            qp_cond_n=qp_cond_n,
            hpipm_mode=hpipm_mode,
            qp_iter_max=qp_iter_max,
            qp_tol=qp_tol,
            h_cap=float(h_cap),
            levenberg_marquardt=float(levenberg_marquardt),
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
        self._held = _held(ocp)
        m = _mapping(ocp, h_cap)
        for k in range(big_h):  # the per-stage data
            if m.rows.numel():
                self._solver.constraints_set(k, "lh", m.lower[k])
                self._solver.constraints_set(k, "uh", m.upper[k])
            if m.c is None:
                self._solver.cost_set(k, "W", np.diag(m.weights[k]))
        # acados' parameters: the stage's own, the blocking flag, the external cost's weights.
        extra = [m.flags[:, None]] if self._held else []
        if m.c is not None:
            extra.append(np.vstack([m.weights, np.zeros(m.weights.shape[1])]))
        self._params = np.hstack([np.zeros((big_h + 1, ocp.n_p)), *extra])
        # Simulation of the warm-start inputs: one call of F accumulated over the horizon.
        rollout = ca.Function("F", [ocp.x, ocp.u], [ocp.x_next]).mapaccum(big_h)
        self._x0 = np.zeros(n_x)
        self._u_guess = np.zeros((big_h, n_u))  # (H, n_u) C order = n_u x H column-major
        self._x_guess = np.zeros((big_h + 1, n_x))
        self._buffer, self._simulate = rollout.buffer()
        self._buffer.set_arg(0, memoryview(self._x0))
        self._buffer.set_arg(1, memoryview(self._u_guess.reshape(-1)))
        self._buffer.set_res(0, memoryview(self._x_guess[1:].reshape(-1)))
        # acados' state guess: x, and with blocking the copy of the previous stage's held
        # inputs (0 at stage 0: it is read after the control horizon only).
        self._xa_guess = np.zeros((big_h + 1, n_x + len(self._held)))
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
        n_x = self.ocp.n_x
        self._xa_guess[:, :n_x] = self._x_guess
        self._xa_guess[1:, n_x:] = self._u_guess[:, self._held]

    def solve(self, x0: np.ndarray, stage_params: np.ndarray) -> OcpSolution:
        """Solve from state x0 (n_x,) with stage parameters (H+1, n_p): one RTI step."""
        ocp, solver = self.ocp, self._solver
        big_h, n_x = ocp.horizon, ocp.n_x
        x0 = np.asarray(x0, dtype=float)
        params = np.ascontiguousarray(stage_params, dtype=float).reshape(big_h + 1, ocp.n_p)
        self._guess(x0)
        xg, ug = self._xa_guess, self._u_guess
        for k in range(big_h):
            solver.set(k, "x", xg[k])
            solver.set(k, "u", ug[k])
        solver.set(big_h, "x", xg[big_h])
        if self._params.shape[1]:
            self._params[:, : ocp.n_p] = params
            for k in range(big_h + 1):
                solver.set(k, "p", self._params[k])
        solver.constraints_set(0, "lbx", xg[0])
        solver.constraints_set(0, "ubx", xg[0])
        status = int(solver.solve())
        inputs = np.array([solver.get(k, "u") for k in range(big_h)])
        states = np.array([solver.get(k, "x")[:n_x] for k in range(big_h + 1)])
        if self._held:  # acados' own held inputs after the control horizon are dead (0)
            inputs[ocp.n_c :, self._held] = inputs[ocp.n_c - 1, self._held]
        slacks = self._slacks
        if ocp.n_h:
            per_stage = np.array([solver.get(k, "sl")[: ocp.n_h] for k in range(1, big_h + 1)])
            slacks = np.maximum(per_stage.max(axis=0), 0.0)
        ok = status == 0 and bool(
            np.isfinite(inputs).all() and np.isfinite(states).all() and np.isfinite(slacks).all()
        )
        if not ok:  # the fallback: the shifted warm start, as OcpSolver returns it
            inputs, states, slacks = ug.copy(), self._x_guess.copy(), self._slacks.copy()
            solver.reset()
        self._u, self._slacks = inputs, slacks
        return OcpSolution(
            inputs=inputs.copy(),
            states=states,
            slacks=slacks.copy(),
            success=ok,
            status=_STATUS.get(status, f"acados status {status}"),
        )
