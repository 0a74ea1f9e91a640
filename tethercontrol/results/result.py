"""The result of a simulation: :class:`SimulationResult`, SI time histories with named columns.

Besides its own fields, a result converts to what users of the neighbouring libraries expect:
:meth:`SimulationResult.to_timeresponse` gives a python-control ``TimeResponseData`` labelled as
``tethercontrol.linearize(..., units="si")`` labels its model, :meth:`SimulationResult.to_pandas`
a ``pandas.DataFrame`` of :meth:`SimulationResult.columns` (pandas is optional), and ``status``,
``message`` and ``success`` read as in scipy's ``OdeResult``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

import numpy as np

from .. import interrupts
from ..errors import ConfigurationError, SimulationError
from ..integrate import integrator
from ..model import beads, kinematics, plant, records
from ..model.orbit import true_anomalies
from ..model.records import Model
from ..problem import signals
from ..problem.build import function_actuators
from ..problem.parameters import System
from .breaking import check_strain
from .outputs import atomic_write

__all__ = ["SimulationResult", "make_result"]

#: The closed loop's columns (in ``extra``) of the commanded value to tether J, by actuator kind.
#: The reel's column is not the command label of :mod:`tethercontrol.problem.signals`: in ``extra``,
#: ``reel_rate_J_m_s`` is the *delivered* rate, after the rate and acceleration limits.
_COMMAND_COLUMNS = {"tension": "tension_cmd_{j}_n", "reel-rate": "reel_rate_cmd_{j}_m_s"}


@dataclass
class SimulationResult:
    """Time history of a nonlinear simulation, in SI (angles in rad, rates per unit of theta).

    :func:`tethercontrol.simulate` builds it; the fields below are its constructor's arguments
    (``n`` output samples, ``N`` tethers).

    Attributes
    ----------
    system : System
        The case simulated.
    theta : ndarray, shape (n,)
        Orbit angle [rad] since the start.
    time_s : ndarray, shape (n,)
        Time [s].
    alpha_rad, gamma_rad : ndarray, shape (n,)
        Pitch (unwrapped) and roll [rad].
    length_m : ndarray, shape (n,)
        Distance ``L`` of the subsatellite from the orbiter's centre of mass [m].
    alpha_dtheta, gamma_dtheta : ndarray, shape (n,)
        Pitch and roll rates in units of the orbital rate.
    length_rate_m_s : ndarray, shape (n,)
        dL/dt [m/s].
    tension_n, strain, unstretched_length_m : ndarray, shape (n, N)
        Tether tensions at the orbiter's attachment, where the reel and the load cell are [N],
        strains there [-] and unstretched lengths [m].
    tension_end_n : ndarray, shape (n, N)
        Tether tensions at the subsatellite [N]: the same as ``tension_n`` for a massless
        tether; less by the tether's weight in the gravity gradient for one with mass. Passing
        None (the default) makes it ``tension_n``.
    events : list of dict
        Every slack/taut transition: ``{"theta": ..., "time_s": ..., "tether": j (from 1),
        "kind": "slack" | "taut"}``, with ``"segment"`` (from 1 at the orbiter) on a tether with
        mass, where each segment goes slack and taut on its own; and every tether cut, with
        ``"kind": "cut"``.
    nfev : int
        Right-hand-side evaluations.
    nsteps : int or None
        Accepted steps (None with ``method="scipy"``: ``solve_ivp`` does not report them).
    wall_s : float
        Wall-clock time of the integration [s].
    method : str
        The integrator that ran: ``"compiled"`` (the compiled DOP853 with event restarts) or
        ``"scipy"`` (``solve_ivp``'s DOP853, restarted at every located event).
    rtol, atol : float
        The relative and absolute tolerances of the run (``atol`` on the nondimensional
        state).
    status : int
        How the integration ended, as in scipy's ``OdeResult``: 0 when it reached the end of the
        interval, otherwise one of the integrator's codes ``STATUS_*`` of
        :mod:`tethercontrol.integrate.integrator` (1 maximum number of steps, 2 step size below round-off,
        3 right-hand side not finite). A failed integration raises :class:`SimulationError` before
        a result exists, so every result that :func:`tethercontrol.simulate` returns has status 0;
        a non-zero status is reserved for a partial result.
    success : bool
        ``status == 0`` (a read-only property).
    message : str
        How the integration ended and with which method (and, in closed loop, with which design).
    state : ndarray, shape (n, 6 + N + 6 B)
        Nondimensional Cartesian states (see :mod:`tethercontrol.model.massless`), with the ``B``
        beads' positions and velocities of tethers with mass (:mod:`tethercontrol.model.beads`; read
        them in metres with :meth:`bead_positions_m`).
    extra : dict of ndarray
        Further named columns of a closed-loop run (commanded and delivered actuator values,
        the controller's switching state), written to the CSV after the others.
    controller : dict or None
        For a closed-loop run: the design's name, law, actuator, switch count and reel travel.
    estimator : dict or None
        For a run with an estimator: its design's name and state, the seed, the number of
        samples and of gated readings, whether (and where) it diverged, the mean NIS and NEES
        with their dimensions, and the RMS pitch and pitch-rate errors.
    estimator_trace : dict of ndarray or None
        For a run with an estimator: its per-sample records (``theta``, ``nis``, ``nees``,
        ``nees_pitch``, ``alpha_err``, ``alpha_dtheta_err``, ``alpha_std``, ``alpha_dtheta_std``,
        ``used``, ``inflation``), nondimensional.
    faults : list of dict
        The run's faults (:mod:`tethercontrol.problem.faults`) as they took effect: a tether cut
        as ``{"kind": "tether-cut", "tether", "theta", "time_s", "requested_theta"}`` (in closed
        loop at the first controller sample at or after the requested time; ``theta`` and
        ``time_s`` None where that sample came after the run's end).
    core_model : ndarray or None
        The compiled model's tether records (:mod:`tethercontrol.model.records`) that the run
        used; :meth:`bead_positions_m` reads the beads through it (None: massless tethers).
    """

    system: System
    theta: np.ndarray
    time_s: np.ndarray
    alpha_rad: np.ndarray
    gamma_rad: np.ndarray
    length_m: np.ndarray
    alpha_dtheta: np.ndarray
    gamma_dtheta: np.ndarray
    length_rate_m_s: np.ndarray
    tension_n: np.ndarray
    strain: np.ndarray
    unstretched_length_m: np.ndarray
    events: list = field(default_factory=list)
    nfev: int = 0
    nsteps: int | None = 0
    wall_s: float = 0.0
    status: int = integrator.STATUS_OK
    message: str = ""
    method: str = "compiled"
    rtol: float = 0.0
    atol: float = 0.0
    state: np.ndarray | None = field(default=None, repr=False)
    extra: dict = field(default_factory=dict)
    controller: dict | None = None
    estimator: dict | None = None
    estimator_trace: dict | None = field(default=None, repr=False)
    faults: list = field(default_factory=list)
    tension_end_n: np.ndarray | None = None
    core_model: Model | None = field(default=None, repr=False)

    def __post_init__(self):
        if self.tension_end_n is None:
            self.tension_end_n = self.tension_n

    @property
    def n_tethers(self) -> int:
        """Number of tethers ``N``."""
        return self.tension_n.shape[1]

    @property
    def true_anomaly_rad(self) -> np.ndarray:
        """The orbiter's true anomaly [rad] at each output sample, continuous (on a circular
        orbit the orbit angle plus its start)."""
        o = self.system.orbit
        if o.eccentricity == 0.0:
            return self.theta + o.true_anomaly_rad
        return true_anomalies(np.ascontiguousarray(self.theta, float), o.eccentricity,
                              o.mean_anomaly0_rad)

    @property
    def success(self) -> bool:
        """True if the integration reached the end of the interval (``status == 0``)."""
        return self.status == integrator.STATUS_OK

    def columns(self) -> dict[str, np.ndarray]:
        """The history as named columns (the CSV layout), each of shape ``(n,)``.

        Returns
        -------
        dict of str to ndarray
            In this order: ``theta_rad`` [rad], ``time_s`` [s], ``true_anomaly_rad`` [rad] (the
            orbiter's, continuous; ``theta`` plus its start on a circular orbit), ``alpha_rad``, ``gamma_rad``
            [rad], ``length_m`` [m], ``alpha_dtheta``, ``gamma_dtheta`` [orbital rates],
            ``length_rate_m_s`` [m/s], ``tension_J_n`` [N] (at the orbiter),
            ``tension_end_J_n`` [N] (at the subsatellite; only for tethers with mass),
            ``strain_J`` [-],
            ``unstretched_J_m`` [m] (J = 1 .. N), then the ``extra`` columns: the closed
            loop's, and ``drum_rate_J_rad_s`` [rad/s] of each winch's drum, J its first
            tether (paying out positive).
        """
        cols = {
            "theta_rad": self.theta,
            "time_s": self.time_s,
            "true_anomaly_rad": self.true_anomaly_rad,
            "alpha_rad": self.alpha_rad,
            "gamma_rad": self.gamma_rad,
            "length_m": self.length_m,
            "alpha_dtheta": self.alpha_dtheta,
            "gamma_dtheta": self.gamma_dtheta,
            "length_rate_m_s": self.length_rate_m_s,
        }
        groups = [("tension", self.tension_n, "_n")]
        if self.system.has_mass:  # (a massless tether's tension is the same at both ends)
            groups.append(("tension_end", self.tension_end_n, "_n"))
        for prefix, arr, suffix in (
            *groups,
            ("strain", self.strain, ""),
            ("unstretched", self.unstretched_length_m, "_m"),
        ):
            for j in range(self.n_tethers):
                cols[f"{prefix}_{j + 1}{suffix}"] = arr[:, j]
        cols.update(self.extra)
        return cols

    def to_csv(self, path) -> None:
        """Write :meth:`columns` to ``path`` as CSV with a header row (SI units in the names).

        Every value is written in full precision (``repr`` of the float). A reading a sensor
        did not give (a ``sensor-dropout``: NaN in ``tension_meas_J_n``) is an empty field;
        NaN anywhere else is an error, not written.

        Parameters
        ----------
        path : str or path-like
            The file to write: written under a temporary name and renamed over any old one,
            so that it is never left half-written.

        Raises
        ------
        SimulationError
            If a column other than a tension reading holds NaN (nothing is written).
        """
        cols = self.columns()
        names = list(cols)
        data = np.column_stack([cols[k] for k in names])
        bad = [k for k in names if not k.startswith("tension_meas_") and np.isnan(cols[k]).any()]
        if bad:
            raise SimulationError(f"internal error: NaN in the history's {', '.join(bad)}")

        def write(tmp):
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(names)
                for i, row in enumerate(data):
                    if i % 20000 == 0:
                        interrupts.check(None)
                    w.writerow(["" if v != v else repr(float(v)) for v in row])

        atomic_write(path, write)

    def to_pandas(self):
        """The history as a ``pandas.DataFrame`` indexed by time.

        pandas is optional: it is imported here, and only here.

        Returns
        -------
        pandas.DataFrame
            One row per output time, the index ``time_s`` [s] (so that ``df.plot()`` and
            ``df.loc[t0:t1]`` work in seconds; ``df.reset_index()`` makes it a column again) and
            the other :meth:`columns` in their order, ``theta_rad`` included.

        Raises
        ------
        ImportError
            If pandas is not installed; the message says how to install it.
        """
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError("SimulationResult.to_pandas() needs pandas, which is not installed: "
                              "pip install pandas") from exc
        cols = self.columns()
        index = pd.Index(cols.pop("time_s"), name="time_s")
        return pd.DataFrame(cols, index=index)

    def _command_kind(self) -> str | None:
        """The actuator kind whose commands ``extra`` holds: ``"tension"``, ``"reel-rate"`` or
        None (an open-loop run, or an estimator without a controller)."""
        for kind, column in _COMMAND_COLUMNS.items():
            if all(column.format(j=j) in self.extra for j in range(1, self.n_tethers + 1)):
                return kind
        return None

    def to_timeresponse(self):
        """The history as a python-control ``TimeResponseData``, in SI, labelled as the states,
        outputs and inputs of ``tethercontrol.linearize(..., units="si")``.

        Returns
        -------
        control.TimeResponseData
            ``time`` is ``time_s`` [s]. ``states`` (``6 + N`` rows): ``alpha_rad``, ``gamma_rad``
            [rad], ``length_m`` [m], ``alpha_rate_rad_s``, ``gamma_rate_rad_s`` [rad/s: the
            ``*_dtheta`` rates times the orbital rate], ``length_rate_m_s`` [m/s] and
            ``unstretched_1_m .. unstretched_N_m`` [m]. ``outputs`` (``3 + N`` rows):
            ``alpha_rad``, ``gamma_rad``, ``length_m`` and ``tension_1_n .. tension_N_n`` [N],
            the true tensions. ``inputs``: for a closed-loop run, what the plant received, under
            the linear model's input labels: the reel rates the reels delivered (after their
            rate and acceleration limits; the ``extra`` column ``reel_rate_J_m_s``) [m/s], or the
            tensions the servos delivered (after their limits and lag; ``tension_J_n``) as
            ``tension_cmd_J_n`` [N], the input of the linear model's ideal servo. None for an
            open-loop run. The controller's own commands (``*_cmd_*`` columns), estimates and
            measurements stay in :meth:`columns` and :meth:`to_pandas`. ``success`` and
            ``message`` are the result's; ``sysname`` is the case name. The response is never
            treated as SISO (``issiso=False``), so ``resp.outputs`` has shape ``(3 + N, n)``;
            index a signal by its label, e.g. ``resp.states["length_rate_m_s"]``. Values are
            absolute, not deviations from an equilibrium.

        Notes
        -----
        python-control is imported here, not when ``tethercontrol`` is imported.
        """
        import control

        n = self.n_tethers
        sc = self.system.scaling  # d/dt = Omega d/dtheta
        states = np.vstack([self.alpha_rad, self.gamma_rad, self.length_m,
                            sc.angle_rate_rad_s(self.alpha_dtheta), sc.angle_rate_rad_s(self.gamma_dtheta),
                            self.length_rate_m_s, self.unstretched_length_m.T])
        outputs = np.vstack([self.alpha_rad, self.gamma_rad, self.length_m, self.tension_n.T])
        kind = self._command_kind()
        inputs = input_labels = None
        if kind is not None:
            inputs = (self.tension_n.T.copy() if kind == "tension" else
                      np.vstack([self.extra[f"reel_rate_{j}_m_s"] for j in range(1, n + 1)]))
            input_labels = signals.command_labels(kind, n, "si")
        title = f"{self.system.name}: nonlinear simulation"
        if self.controller is not None:
            title += f", closed loop with {self.controller.get('name', 'a controller')!r}"
        return control.TimeResponseData(
            self.time_s, outputs, states=states, inputs=inputs, issiso=False,
            output_labels=signals.output_labels(n, "si"),
            state_labels=signals.state_labels(n, "si"), input_labels=input_labels,
            title=title, sysname=self.system.name, success=self.success, message=self.message,
            plot_inputs=inputs is not None)

    def event_counts(self) -> dict[str, list[int]]:
        """Number of slack and taut transitions per tether.

        Returns
        -------
        dict of str to list of int
            ``{"slack": [...], "taut": [...]}``, one count per tether (tether 1 first); on a
            tether with mass every segment's transitions count.
        """
        n = self.n_tethers
        slack = [0] * n
        taut = [0] * n
        for e in self.events:
            if e["kind"] in ("slack", "taut"):  # (a tether cut is an event of another kind)
                (slack if e["kind"] == "slack" else taut)[e["tether"] - 1] += 1
        return {"slack": slack, "taut": taut}

    def summary(self) -> dict:
        """JSON-ready summary: case, parameters, tension and angle extremes, events, cost, and
        how the integration ended (``status``, ``success``, ``message``).

        Returns
        -------
        dict
            ``case`` and ``parameters`` (:meth:`System.to_dict <tethercontrol.System.to_dict>`),
            ``axial_stiffness_n``, ``orbits``, ``method``, ``rtol``, ``atol``, the mean, largest
            and smallest tension per tether [N] and the mean total tension [N], the largest
            ``|alpha|`` and ``|gamma|`` [rad], the smallest and largest distance [m],
            :meth:`event_counts`, ``nfev``, ``nsteps``, ``wall_s`` [s], ``status``,
            ``success``, ``message``, the largest strain per tether against its breaking
            strain, ``slack_fraction`` (the share of the output samples at which each tether
            carries no tension: a tether that starts slack and stays so has no event, but 1
            here), the ``controller`` and ``estimator`` dicts, and the ``faults`` as they took
            effect (a tether cut: ``{"kind", "tether", "theta", "time_s", "requested_theta"}``;
            ``theta`` None for one that came after the run's end).
        """
        return {
            "case": self.system.name,
            "parameters": self.system.to_dict(),
            "axial_stiffness_n": [t.axial_stiffness_n for t in self.system.tethers],
            "orbits": float(self.theta[-1] / (2 * math.pi)),
            "method": self.method,
            "rtol": self.rtol,
            "atol": self.atol,
            "mean_tension_n": self.tension_n.mean(axis=0).tolist(),
            "max_tension_n": self.tension_n.max(axis=0).tolist(),
            "mean_total_tension_n": float(self.tension_n.sum(axis=1).mean()),
            "max_abs_alpha_rad": float(np.max(np.abs(self.alpha_rad))),
            "max_abs_gamma_rad": float(np.max(np.abs(self.gamma_rad))),
            "min_length_m": float(self.length_m.min()),
            "max_length_m": float(self.length_m.max()),
            "event_counts": self.event_counts(),
            "nfev": int(self.nfev),
            "nsteps": None if self.nsteps is None else int(self.nsteps),
            "wall_s": float(self.wall_s),
            "status": int(self.status),
            "success": bool(self.success),
            "message": self.message,
            "min_tension_n": self.tension_n.min(axis=0).tolist(),
            "max_strain": self.strain.max(axis=0).tolist(),
            "breaking_strain": [t.breaking_strain for t in self.system.tethers],
            "max_strain_over_breaking": float(np.max(
                self.strain.max(axis=0) / np.array([t.breaking_strain for t in self.system.tethers]))),
            "slack_fraction": (self.tension_n <= 0.0).mean(axis=0).tolist(),
            "controller": self.controller,
            "estimator": self.estimator,
            "faults": self.faults,
        }

    def bead_positions_m(self, tether: int) -> np.ndarray:
        """Positions of a tether's nodes: its attachment point, its beads, the subsatellite.

        Parameters
        ----------
        tether : int
            The tether, counted from 1.

        Returns
        -------
        ndarray, shape (n, beads + 2, 3)
            Positions [m] of the attachment point, the beads from the orbiter's end, and the
            subsatellite, in the orbital frame (x0 orbit normal, y0 up, z0 along the flight)
            relative to the orbiter's centre of mass. A massless tether has the two ends only
            (it is straight).

        Raises
        ------
        ConfigurationError
            If ``tether`` is not a whole number from 1 to ``N``.
        """
        n = self.n_tethers
        if not (isinstance(tether, int | np.integer) and 1 <= tether <= n):
            raise ConfigurationError(f"tether must be a number from 1 to {n}, got {tether!r}")
        model = self.core_model
        if model is None:  # (a result built without one: massless tethers)
            model = records.model_record(np.zeros((n, 3)), np.ones(n), np.zeros(n))
        nodes = beads.bead_positions(self.state, model, tether - 1)
        sc = self.system.scaling
        nodes[:, 0] = sc.length(np.array(self.system.tethers[tether - 1].attachment_m))
        return sc.length_m(nodes)

    def deflection_m(self, tether: int):
        """The shape of a tether against its chord (attachment to subsatellite).

        Parameters
        ----------
        tether : int
            The tether, counted from 1.

        Returns
        -------
        fraction : ndarray, shape (n, beads + 2)
            Each node's distance along the chord as a fraction of it [-] (0 at the attachment,
            1 at the subsatellite).
        in_plane_m : ndarray, shape (n, beads + 2)
            Each node's deflection from the chord in the orbital plane [m] (normal to the
            chord, positive along the flight for a vertical tether).
        out_of_plane_m : ndarray, shape (n, beads + 2)
            Each node's deflection along the orbit normal x0 [m].

        Raises
        ------
        ConfigurationError
            If ``tether`` is not a whole number from 1 to ``N``.

        Notes
        -----
        A massless tether is straight: its two ends only, both deflections zero.
        """
        nodes = self.bead_positions_m(tether)
        a, b = nodes[:, :1], nodes[:, -1:]
        chord = b - a
        length = np.linalg.norm(chord, axis=2, keepdims=True)
        e_ax = chord / length
        frac = np.sum((nodes - a) * e_ax, axis=2) / length[..., 0]
        off = nodes - (a + frac[..., None] * chord)
        e_out = np.broadcast_to([1.0, 0.0, 0.0], e_ax.shape)
        e_in = np.cross(e_out, e_ax)
        e_in /= np.linalg.norm(e_in, axis=2, keepdims=True)
        return frac, np.sum(off * e_in, axis=2), np.sum(off * e_out, axis=2)

    def plot(self, kind: str = "overview"):
        """Plot the history (:func:`tethercontrol.results.plotting.plot_result`).

        Parameters
        ----------
        kind : {"overview", "tension", "pitch", "actuators", "estimate", "shape"}, optional
            ``overview`` (the default): tensions, pitch and roll, and distance ``L``, stacked.
            ``tension``: the tensions alone. ``pitch``: pitch alone. ``actuators``: commanded
            against delivered actuator values of a closed-loop run. ``estimate``: the estimator
            against the truth. ``shape``: each tether's in-plane and out-of-plane deflection
            from its chord at six instants (tethers with mass).

        Returns
        -------
        matplotlib.figure.Figure
            The figure (not shown; save it with ``fig.savefig``).

        Raises
        ------
        ConfigurationError
            If ``kind`` is not one of the above.
        """
        from .plotting import plot_result

        return plot_result(self, kind=kind)


def make_result(system, prob, t_eval, Y, events, nfev, nsteps, wall, method, rtol, atol,
                lam=None, strain=None, *, status=integrator.STATUS_OK, unstretched=None):
    """Assemble a :class:`SimulationResult` from nondimensional states (and, if the caller has
    them, tensions and strains: the closed loop changes its actuators from sample to sample;
    and the unstretched lengths deployed, where they are not the states': tension servos on
    beaded tethers).

    ``status`` is the integrator's code (``integrator.STATUS_*``; 0, the default, for a run that
    reached the end); the message starts with its description."""
    sc = prob.scaling
    Y = np.ascontiguousarray(Y, dtype=float)  # (one compiled version of the kernels below)
    if Y.shape[0] != t_eval.size:
        raise SimulationError(
            f"internal error: {Y.shape[0]} output samples for {t_eval.size} requested times"
        )
    if lam is None and prob.length_function is None:
        lam, strain = plant.tensions_and_strains(t_eval, Y, prob.model, prob.act)
    elif lam is None:
        n = prob.n_tethers
        lam = np.empty((Y.shape[0], n))
        strain = np.empty_like(lam)
        fixed = prob.fixed_model
        for i, t in enumerate(t_eval):
            li, si = plant.tensions_and_strains(t_eval[i:i + 1], Y[i:i + 1], fixed,
                                                function_actuators(prob, t))
            lam[i], strain[i] = li[0], si[0]
    if prob.strain_limit is not None:
        check_strain(t_eval, strain, prob.strain_limit)
    lam_end = lam
    if prob.n_beads:
        # (with damping, the strain rate's reel term is the open-loop program's: a closed
        # loop's commanded reel rate is left out of this output, not of the dynamics)
        if prob.length_function is None:
            lam_end = plant.end_tensions(t_eval, Y, prob.model, prob.act)
        else:
            lam_end = np.vstack([plant.end_tensions(
                t_eval[i:i + 1], Y[i:i + 1], prob.fixed_model,
                function_actuators(prob, t))[0] for i, t in enumerate(t_eval)])
        massless = prob.model["beads"] == 0
        lam_end[:, massless] = lam[:, massless]
    alpha, gamma, ell, dalpha, dgamma, dell = kinematics.angles(Y[:, :3], Y[:, 3:6])
    ev_list = _event_list(prob, events)
    result = SimulationResult(
        system=system,
        theta=t_eval,
        time_s=sc.time_s(t_eval),
        alpha_rad=np.unwrap(alpha),
        gamma_rad=gamma,
        length_m=sc.length_m(ell),
        alpha_dtheta=dalpha,
        gamma_dtheta=dgamma,
        length_rate_m_s=sc.length_rate_m_s(dell),
        tension_n=sc.force_n(lam),
        strain=strain,
        unstretched_length_m=sc.length_m(Y[:, 6:6 + prob.n_tethers] if unstretched is None
                                         else unstretched),
        tension_end_n=sc.force_n(lam_end),
        core_model=prob.model,
        events=ev_list,
        nfev=int(nfev),
        nsteps=None if nsteps is None else int(nsteps),
        wall_s=wall,
        status=int(status),
        message=f"{integrator.STATUS_MESSAGES.get(status, f'integrator status {status}')} "
        f"({method} DOP853, {len(ev_list)} slack/taut events located)",
        method=method,
        rtol=rtol,
        atol=atol,
        state=Y,
    )
    for w in system.winches:  # (the drums' rates, paying out positive)
        base = int(prob.model[0]["w_base"])
        result.extra[f"drum_rate_{w.tether}_rad_s"] = (
            sc.length_rate_m_s(Y[:, base + w.tether - 1]) / w.drum_radius_m)
    return result


def _event_list(prob, events) -> list:
    """The integrator's events as records: each event function is a tether's (massless) or one
    of its segments' (beaded: ``"segment"``, 1 at the orbiter)."""
    sc = prob.scaling
    ev_t, ev_j, ev_d = events
    tether, segment = records.event_segments(prob.model)
    out = []
    for t, i, d in zip(ev_t, ev_j, ev_d, strict=True):
        j = int(tether[int(i)])
        e = {"theta": float(t), "time_s": float(sc.time_s(t)), "tether": j + 1,
             "kind": "taut" if d > 0 else "slack"}
        if prob.model[j]["beads"] > 0:
            e["segment"] = int(segment[int(i)]) + 1
        out.append(e)
    return out
