"""The tether cuts of a run: when they happen, the laws after them, and what the result records.

A case's ``tether-cut`` faults (:mod:`tethercontrol.problem.faults`) become the loop's
:data:`~tethercontrol.loop.reconfigure.Cut` records: the orbit angle, the tether, and the
controller from then on, which is the run's design bound again to the case without the tethers
cut so far (its equilibrium, gains and limits are those of the tethers that remain) and embedded
into the loop's tethers (:class:`~tethercontrol.loop.reconfigure.Reduced`). In open loop a cut
takes effect at its time exactly; in closed loop at the first controller sample at or after it.
A tether with ``on_break = "cut"`` is cut where it breaks (the integrator locates the crossing
of its breaking strain), and the law is bound again at the end of that controller sample
(:func:`break_rebinder`). The result lists each cut among its events (``kind = "cut"``) and in
``r.faults``.
"""

from __future__ import annotations

from ..errors import ConfigurationError, SimulationError
from ..loop.controller import law_form
from ..loop.reconfigure import Cut, Reduced

__all__ = ["break_rebinder", "clear_cut_strains", "may_break", "plan_cuts", "record_cuts"]


def _check_supported(system, controller):
    if system.reel.program == "function":
        raise ConfigurationError("a tether cut needs a constant or exponential reel program, "
                                 "not a Python function")
    if controller is not None and not _is_design(controller):
        raise ConfigurationError("a tether cut in closed loop needs a shipped design or a design "
                                 "file: the law is designed again for the tethers that remain")


def _is_design(controller) -> bool:
    from ..design.files import Design

    return isinstance(controller, Design | str) or hasattr(controller, "__fspath__")


def plan_cuts(system, theta_end, controller, parts) -> tuple:
    """The :data:`~tethercontrol.loop.reconfigure.Cut` records of ``system``'s faults, by time
    (``theta_end``: the run's end; ``controller``: what the user passed, ``parts`` the loop's
    parts for the whole case). Refuses what a cut cannot run with, saying why."""
    faults = sorted(system.faults, key=lambda f: f.theta(system.orbit.rate_rad_s))
    if not faults:
        return ()
    _check_supported(system, controller)
    n = system.n_tethers
    cut, out = set(), []
    for f in faults:
        f.check(n, theta_end, system.orbit.rate_rad_s)
        if f.tether - 1 in cut:
            raise ConfigurationError(f"fault.tether: tether {f.tether} is cut twice (each tether "
                                     "at most once)")
        cut.add(f.tether - 1)
        if len(cut) == n:
            raise ConfigurationError(f"fault.tether: the faults cut every tether (1 to {n}); at "
                                     "least one must remain")
        ctrl = None
        if controller is not None:
            ctrl = _after(system, controller, sorted(set(range(n)) - cut), parts)
        out.append(Cut(f.theta(system.orbit.rate_rad_s), f.tether - 1, ctrl))
    return tuple(out)


def may_break(system, check_strain: bool = True) -> bool:
    """True if a tether of ``system`` is cut where it breaks (``on_break = "cut"``) and the run
    watches the strain."""
    return check_strain and any(t.on_break == "cut" for t in system.tethers)


def break_rebinder(system, controller, parts):
    """For a closed-loop run whose tethers may break and be cut (:func:`may_break`): the
    function ``keep -> controller`` that binds the run's design again to the tethers ``keep``
    (indices from 0) that remain, embedded in the loop's tethers, as after a planned cut; None
    in open loop. Refuses what it could not rebind, saying why."""
    if controller is None:
        return None
    _check_supported(system, controller)
    if system.faults:
        raise ConfigurationError("tether.on_break = \"cut\" with tether-cut faults in closed loop "
                                 "is not supported yet: give one or the other")
    bound = {}

    def rebind(keep):
        key = tuple(keep)
        if key not in bound:
            try:
                bound[key] = _after(system, controller, list(keep), parts)
            except ConfigurationError as exc:
                raise SimulationError(f"a tether broke and was cut, and the law cannot be bound "
                                      f"again to the tethers that remain: {exc}") from None
        return bound[key]

    return rebind


def _after(system, controller, keep, parts):
    """The run's design bound to the case with the tethers ``keep`` alone, embedded."""
    from ..design.assembly import assemble_controller

    # (the law is designed on the ideal reels: the reduced case leaves the winches out, whose
    # torque limits were set for the tethers' shared load)
    reduced = system.replace(tethers=tuple(system.tethers[j] for j in keep), faults=(),
                             winches=(),
                             name=f"{system.name} (tethers {', '.join(str(j + 1) for j in keep)})")
    if reduced.scaling != system.scaling:
        raise ConfigurationError("a tether cut needs the longest tether to remain (the law after "
                                 "the cut is designed in the case's own units)")
    inner, act, _ = assemble_controller(controller, reduced, remaining=True)
    if inner.kind != parts.controller.kind:
        raise ConfigurationError("internal error: the law after the cut commands another "
                                 "actuator")
    reduced_ctrl = Reduced(inner, keep, system.n_tethers)
    scheduled = hasattr(parts.controller, "schedule_form")  # (then the loop runs in Python)
    if not scheduled and (law_form(parts.controller, system.n_tethers) is not None) != (
            law_form(reduced_ctrl, system.n_tethers) is not None):
        raise ConfigurationError("internal error: the law after the cut runs on another path")
    return reduced_ctrl


def clear_cut_strains(strain, t_eval, cuts, applied) -> None:
    """A cut tether's strain after its cut (``applied``: the orbit angles the cuts took effect
    at), in place: zero, as it carries no load (the loops report a geometric strain for it, or
    a servo's of zero tension). Before the result checks strains against the breaking one."""
    for c, theta in zip(cuts, applied, strict=False):
        strain[t_eval > theta, c.tether] = 0.0


def record_cuts(result, cuts, applied, scaling, breaks=()) -> None:
    """The cuts as they took effect (``applied``: their orbit angles, in order) in ``result``'s
    events (``kind = "cut"``) and ``result.faults``, with the tethers that broke and were cut
    there (``breaks``: :data:`~tethercontrol.loop.reconfigure.Cut` records; ``"cause":
    "break"``, the planned ones' ``"fault"``). A cut whose controller sample came after the
    run's end did not take effect: its ``theta`` and ``time_s`` are None."""
    applied = list(applied) + [None] * (len(cuts) - len(applied))
    records = [{"kind": "tether-cut", "cause": "fault", "tether": c.tether + 1,
                "theta": None if theta is None else float(theta),
                "time_s": None if theta is None else float(scaling.time_s(theta)),
                "requested_theta": float(c.theta)} for c, theta in zip(cuts, applied, strict=True)]
    records += [{"kind": "tether-cut", "cause": "break", "tether": c.tether + 1,
                 "theta": float(c.theta), "time_s": float(scaling.time_s(c.theta)),
                 "requested_theta": None} for c in breaks]
    result.faults = records
    result.events = sorted(result.events + [{"theta": r["theta"], "time_s": r["time_s"],
                                             "tether": r["tether"], "kind": "cut"}
                                            for r in records if r["theta"] is not None],
                           key=lambda e: e["theta"])
