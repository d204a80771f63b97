"""One coupling step of the RBSN lattice: the event loop from λ = 0 to λ = 1.

All loads and prescribed displacements go linearly in λ from the state at the start of
the step to its end, so for the current stiffness the response is affine in λ. The loop
finds the next element to reach its strength (:func:`lattice.fracture.next_critical`),
breaks it (one saw-tooth; one element per solve), brings the change into the
factorisation (Woodbury, :class:`lattice.stiffness.Stiffness`) and goes on from the same
λ, until no element is critical up to λ = 1.

Around the fracture events:

- sliding bases with the secant law (:mod:`lattice.slip`): their caps are lowered on
  the end state at the step's start, and checked again once an element that broke is
  through its teeth;
- sliding bases with the Coulomb law (:mod:`lattice.friction` at the elements,
  :mod:`lattice.node_contact` at the nodes; :mod:`lattice.contact_events`): a stuck
  contact begins to slide where its in-plan force reaches its cap, and a sliding one
  sticks where its slip would turn back; each switch is an event of the same loop (a
  low-rank change);
- fluid in the fracture cells (``fracture_fluid: volume``) keeps its volume through an
  event: its pressure drops by ``dp``, the same on every wet facet, as the crack widens;
- cracks close and open (``crack_closure: true``): a damaged element whose gap (its
  normal elongation less the stress-free one) falls to zero carries compression, and
  the shear that comes with it, with its intact springs, and gives them up where the
  gap opens again; each closing and opening is an event of the same loop (a low-rank
  change, :func:`lattice.fracture.next_closure`).

The loop's state (:class:`InStep`) is what a restart file stores inside a step.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from coupler import parallel

from .fracture import (closure_due, most_stressed, next_closure, next_critical,
                       stress_measure)
from .contact_events import ContactEvents
from .slip import SLIP_EVENT_ITERATIONS, SLIP_ITERATIONS, SLIP_RTOL

__all__ = ["InStep", "CouplingStep", "BEAT_EVERY"]

TOLERANCE = 1e-9     # an element whose stress ratio is within this of 1 is critical now
BEAT_EVERY = 25      # fracture events between two heartbeats of a step


@dataclass
class InStep:
    """The event loop's state inside a coupling step of length ``dt`` [s].

    Attributes
    ----------
    lam : load factor reached (0 start, 1 end of the step).
    dp : pressure change [Pa] of the fluid on the wet facets so far.
    v_held : fluid volume [m³] to keep through the event just made (None: none).
    broken : fracture events in this step.
    unsettled : element broken since the slip caps were checked (-1: none).
    through : elements through their teeth since then.
    switches : cracks closed or opened in this step.
    slides : frictional contacts that began to slide or stuck in this step.
    """
    dt: float
    lam: float = 0.0
    dp: float = 0.0
    v_held: float | None = None
    broken: int = 0
    unsettled: int = -1
    through: int = 0
    switches: int = 0
    slides: int = 0

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, state: dict, dt: float) -> InStep:
        if state["dt"] != dt:
            raise ValueError(f"rbsn: the step resumed is {state['dt']:g} s long, "
                             f"not {dt:g} s")
        return cls(**{k: state[k] for k in ("dt", "lam", "dp", "v_held", "broken",
                                            "unsettled", "through")},
                   switches=state.get("switches", 0), slides=state.get("slides", 0))


@dataclass
class EndStates:
    """Solutions (grid DOF order) at λ = 0 and 1, and the response to a unit rise of the
    fluid pressure on the wet facets with the supports held at zero (None: no fluid)."""
    start: np.ndarray
    end: np.ndarray
    unit: np.ndarray | None = None

    @classmethod
    def of(cls, solutions) -> EndStates:
        return cls(*solutions)


class CouplingStep(ContactEvents):
    """The step from the lattice's present state over ``dt`` [s] (``lattice``: the
    :class:`lattice.rbsn.RBSN` component, whose state it advances)."""

    def __init__(self, lattice, dt: float, resume: dict | None) -> None:
        self.lat = lat = lattice
        g = lat.grid
        self.t_a, self.dt = lat.time, dt
        self.inp_a, self.inp_b = lat.inputs_before, lat.inputs
        # stiffness and strength from the saturation at the end of the step (staggered)
        self.saturation = S_b = lat.element_mean(self.inp_b["saturation"])
        self.raw_springs = lat.element_springs(S_b)
        lat.springs = self.raw_springs
        if lat.slip:
            lat.springs = lat.slip.apply(self.raw_springs, g.dim)
        self.tensile, self.energy, lat.over_crack_band = lat.material.strengths(
            g, S_b, lat.time, lat.excluded, lat.dfn_factor, lat.supports.contacts,
            lat.fracture.contact, self.raw_springs)
        self._init_contacts(lat, S_b, lat.springs, refresh=resume is None)
        self.eps_a, self.eps_b = lat.step_eigenstrains(
            self.inp_a, self.inp_b, lat.springs,
            start=None if resume is None else lat.eigenstrain_at_step_start)
        lat.eigenstrain_at_step_start = self.eps_a
        held = lat.supports
        self.held_a, self.held_b = held.values(g.x, self.t_a), held.values(g.x, self.t_a + dt)
        self.force_a, self.force_b = ((lat.external(self.t_a), lat.external(self.t_a + dt))
                                      if lat.tractions else (0.0, 0.0))
        self.K = lat.stiffness.matrix(lat.fracture.damaged(lat.springs))
        self._contacts_in_matrix()
        self.p_ref = lat.reference_pressure()        # the same all step
        self.qa, self.qb = self.prestresses()
        pf = self.inp_b.get("fracture_liquid_pressure")
        self.wet = np.isfinite(pf) if pf is not None else np.zeros(g.n_elements, bool)
        self.unit_push = None
        if lat.config["fracture_fluid"] == "volume" and self.wet.any():
            self.unit_push = np.zeros((g.n_elements, lat.geometry.ndof))
            self.unit_push[self.wet, 0] = -g.area[self.wet]   # a unit rise on the wet facets
        self.U: EndStates | None = None    # solutions carried through an event (Woodbury)
        self.closing = lat.config["crack_closure"]
        self.mine = parallel.my_share(g.n_elements)   # the elements this process searches
        self.flips = np.zeros(g.n_elements, np.int64)        # closure switches this step
        self.just_closed = np.zeros(g.n_elements, bool)      # cracks switched at this λ
        self.lam_of_just = -1.0
        self.gap_offsets = None     # the stress-free parts of the gaps at both ends
        self.state = InStep(dt) if resume is None else InStep.from_dict(resume, dt)
        if resume is not None:    # inside this step (a restart file): factorise afresh
            self.U = self.solve()
        elif lat.slip:            # the slip caps at the end of the step
            self.U = self.solve()
            self.settle(SLIP_RTOL, SLIP_ITERATIONS, "of the step")
        # the fluid's push on the faces is not carried by the solid: strength, crack
        # opening and crack volume use the solid force, the total plus that push
        self.wet_area = np.where(self.wet, g.area, 0.0)
        self.push_a = lat.loading.fluid_push(self.inp_a, self.p_ref, lat.time)
        self.push_b = lat.loading.fluid_push(self.inp_b, self.p_ref, lat.time)

    # ----------------------------------------------------------- solves
    def prestresses(self) -> tuple[np.ndarray, np.ndarray]:
        """Prestress forces (m, ndof) at both ends, the Coulomb contacts' included."""
        lat = self.lat
        q = (lat.prestress(self.inp_a, lat.springs, self.eps_a, self.p_ref),
             lat.prestress(self.inp_b, lat.springs, self.eps_b, self.p_ref))
        if self.contact is None:
            return q
        return tuple(self.contact.prestress(qq) for qq in q)

    def solve(self, factorise: bool = True) -> EndStates:
        """The end states of the step (and the unit fluid response, with fluid)."""
        lat = self.lat
        k = lat.fracture.damaged(lat.springs)
        rhs = [lat.stiffness.load_vector(self.qa, k) + self.force_a,
               lat.stiffness.load_vector(self.qb, k) + self.force_b]
        held = [self.held_a, self.held_b]
        self._contact_loads(rhs)
        if self.unit_push is not None:
            rhs.append(lat.stiffness.load_vector(self.unit_push, k))
            held.append(np.zeros_like(self.held_a))
        return EndStates.of(lat.stiffness.solve(self.K, rhs, held, lat.supports.rows,
                                                factorise=factorise))

    def forces(self, u, q, k) -> np.ndarray:
        """(m, ndof) element forces for displacements ``u``, prestress ``q`` and springs
        ``k``, the sliding contacts' lost stiffness included."""
        f = self.lat.geometry.forces(u, q, k)
        if self.contact is not None:
            self.contact.correct_forces(f, self.lat.geometry, u)
        return f

    def respring(self, e: np.ndarray, dk: np.ndarray, axes=None) -> None:
        """After the springs of elements ``e`` (k,) changed by ``dk`` (k, ndof; along
        ``axes``, see :meth:`lattice.stiffness.Stiffness.change`): only their prestress
        changes, and the Woodbury update's own columns give the end states without a
        solve (None without Woodbury: solve afresh)."""
        lat = self.lat
        qa_new, qb_new = self.prestresses()
        dq = np.stack([qa_new[e] - self.qa[e], qb_new[e] - self.qb[e]], axis=2)
        self.qa, self.qb = qa_new, qb_new
        self.U = self.resolve(e, dk, dq, axes) if lat.stiffness.woodbury else None

    def resolve(self, e, dk, dq, axes=None) -> EndStates | None:
        """The end states (and the unit response, if solved for) after the springs of
        elements ``e`` (k,) changed by ``dk`` (along ``axes``), from the Woodbury
        update's own columns: the right-hand sides changed by ``B_eᵀ c`` only (their
        prestress change ``dq`` (k, ndof, 2) and their share of the prescribed
        displacements, both along the update's axes; nothing for the unit response,
        whose prestress does not depend on damage)."""
        lat = self.lat
        pos = lat.supports.position[lat.geometry.edofs[e]]   # (k, 2 ndof) among the held
        held = pos >= 0
        uD = np.zeros(pos.shape + (2,))
        uD[held] = np.column_stack([self.held_a, self.held_b])[pos[held]]
        BuD = np.einsum("kai,kic->kac", lat.geometry.B[e], uD)
        if axes is None:
            c = -dq - dk[:, :, None] * BuD
        else:   # dq lies along the axes: its coefficients, and those of the lifting
            gram = np.einsum("kar,kas->krs", axes, axes)
            c = (np.linalg.solve(gram, -np.einsum("kar,kac->krc", axes, dq))
                 - dk[:, :, None] * np.einsum("kar,kac->krc", axes, BuD))
        c = c.reshape(-1, 2)
        if self.unit_push is not None:     # the unit-push column solved with the end states
            c = np.column_stack([c, np.zeros(c.shape[0])])
        return self.states_of(lat.stiffness.resolve(c))

    @staticmethod
    def states_of(U) -> EndStates | None:
        """The :class:`EndStates` of the solutions ``U`` (None: none)."""
        return None if U is None else EndStates.of(U)

    def settle(self, rtol: float, iterations: int, what: str) -> None:
        """The slip caps on the end state (secant iteration): the elements whose cap
        drops by more than ``rtol`` take it (K in place, the factors by Woodbury), and
        the end states are solved again, until none does (or ``iterations``)."""
        lat = self.lat
        for it in range(iterations):
            if self.U is None:
                self.U = self.solve(factorise=not lat.stiffness.woodbury)
            slid, dk = lat.slip.lower(self.raw_springs, self.saturation, self.U.end,
                                      lat.geometry, lat.time, lat.fracture.stiffness_factor(),
                                      rtol)
            if slid.size == 0:
                break
            lat.springs = lat.slip.apply(self.raw_springs, lat.grid.dim)
            self.gap_offsets = None
            lat.stiffness.change(slid, dk, self.K)
            lat.slip.updates += 1
            if lat.heartbeat is not None:
                lat.heartbeat(self.t_a, f"slip caps {what}: update {it + 1}, "
                                        f"{slid.size} elements")
            self.respring(slid, dk)

    # ------------------------------------------------------------ the loop
    def solid(self, s_a, s_b, lam, dp) -> np.ndarray:
        """Forces the solid carries at λ with the fluid pressure change ``dp``."""
        out = s_a + lam * (s_b - s_a)
        out[:, 0] += self.push_a + lam * (self.push_b - self.push_a) + dp * self.wet_area
        return out

    def _current(self):
        """Displacements and forces at both ends for the present stiffness, the fluid's
        pressure change included (and the volume kept through the last event)."""
        lat, st = self.lat, self.state
        if self.U is None:
            # woodbury: factorise once per step, fracture events update the factors
            fresh = st.broken == st.switches == st.slides == 0 and not lat.slip
            self.U = self.solve(factorise=fresh or not lat.stiffness.woodbury)
        k = lat.fracture.damaged(lat.springs)
        ua, ub = self.U.start, self.U.end
        sa, sb = self.forces(ua, self.qa, k), self.forces(ub, self.qb, k)
        if self.unit_push is None:
            return ua, ub, sa, sb
        uu, su = self.U.unit, self.forces(self.U.unit, self.unit_push, k)
        if st.v_held is not None:   # the volume before the event, at this λ
            mask = self.wet & (lat.fracture.factor() < 1.0)
            su_solid = su.copy()
            su_solid[:, 0] += self.wet_area
            v_now = lat.crack_volume(ua + st.lam * (ub - ua) + st.dp * uu,
                                     self.solid(sa, sb, st.lam, 0.0) + st.dp * su_solid, mask)
            v_unit = lat.crack_volume(uu, su_solid, mask)
            if v_unit > 0:
                st.dp -= (v_now - st.v_held) / v_unit
            st.v_held = None
        return ua + st.dp * uu, ub + st.dp * uu, sa + st.dp * su, sb + st.dp * su

    def _place(self, ua, ub, sa, sb) -> np.ndarray:
        """Set the lattice's state at the present λ; returns its forces."""
        lat, lam = self.lat, self.state.lam
        lat.u = ua + lam * (ub - ua)
        s = sa + lam * (sb - sa)
        lat.forces = s
        lat.eigenstrain_now = self.eps_a + lam * (self.eps_b - self.eps_a)
        lat.path.append((self.t_a + lam * self.dt, *lat.load_point(s)))
        return s

    def gaps(self, ua, ub) -> tuple[np.ndarray, np.ndarray]:
        """(m,) gaps [m] of the elements at both ends: the solid's normal force with
        the intact normal spring over that spring (its normal elongation less the
        stress-free one; negative: the faces of a crack would overlap)."""
        lat, kn = self.lat, self.lat.springs[:, 0]
        if self.gap_offsets is None:    # the same all step, but for the slip caps' springs
            intact = np.ones(lat.grid.n_elements)
            self.gap_offsets = [
                lat.loading.prestress(inp, lat.springs, eps, intact, self.p_ref, lat.time,
                                      lat.geometry.ndof)[:, 0] + push
                for inp, eps, push in ((self.inp_a, self.eps_a, self.push_a),
                                       (self.inp_b, self.eps_b, self.push_b))]
        pushed = self.state.dp * self.wet_area
        ga, gb = (lat.geometry.normal_opening(u) + (offset + pushed) / kn
                  for u, offset in zip((ua, ub), self.gap_offsets))
        return ga, gb

    def _closures_now(self, ga, gb) -> bool:
        """Close the cracks whose gap (``ga`` at λ = 0, ``gb`` at 1) is at or below zero
        now and open the closed ones whose gap is above it (the springs changed by
        Woodbury); True where any did."""
        lat, st, f = self.lat, self.state, self.lat.fracture
        if st.lam != self.lam_of_just:
            self.just_closed[:], self.lam_of_just = False, st.lam
        to_close, to_open = closure_due(f, ga + st.lam * (gb - ga), gb - ga,
                                        self.just_closed, self.flips)
        if not (to_close.size or to_open.size):
            return False
        e = np.concatenate([to_close, to_open])
        dk = (1.0 - f.factor()[e])[:, None] * lat.springs[e]
        dk[to_close.size:] *= -1.0
        f.closed[to_close], f.closed[to_open] = True, False
        f.closures += e.size
        self.just_closed[e] = True
        self.flips[e] += 1
        st.switches += e.size
        lat.stiffness.change(e, dk, self.K)
        self.respring(e, dk)
        if st.switches > 4 * lat.config["max_events"]:
            raise RuntimeError(f"more than {4 * lat.config['max_events']} crack closings "
                               f"and openings in one step at t = {self.t_a:g} s: shorten "
                               f"the coupling step")
        return True

    def _slip_check_due(self, e: int) -> bool:
        """Whether the slip caps are to be checked before element ``e`` (-1: none) is
        handled: once the element that broke is through its teeth (the next event is
        elsewhere, or there is none), with slip_check_every N once N are through."""
        st = self.state
        if st.unsettled < 0 or e == st.unsettled:
            return False
        st.unsettled = -1
        st.through += 1
        if st.through >= self.lat.slip_every or e < 0:
            st.through = 0
            return True
        return False

    def _switch_comes_first(self, gaps, ends, lam_next: float, e: int) -> bool:
        """Advance to the next crack to close or open, or contact to slide (``gaps``,
        ``ends``: at both ends), where it comes no later than the next fracture event
        (at ``lam_next``; element ``e``, -1: none); True if so."""
        st = self.state
        lam = np.inf
        if self.closing:
            lam = next_closure(self.lat.fracture, *gaps, st.lam, self.flips)
        if self.contacts:
            lam = min(lam, self._next_slip(ends))
        if lam > (lam_next if e >= 0 else 1.0):
            return False
        st.lam = lam
        return True

    def _initiates(self, e: int) -> bool:
        """Record the first crack at element ``e``; True where the step ends there."""
        lat = self.lat
        if (lat.initiation is None and lat.fracture.contact[e] < 0   # a crack, not a slip
                and (lat.initiation_elements is None or lat.initiation_elements[e])):
            lat.initiation = (self.t_a + self.state.lam * self.dt, lat.u.copy())
            return lat.stop_at_initiation   # the state at the first crack ends the step
        return False

    def _break(self, e: int, s_solid: np.ndarray) -> None:
        """Element ``e`` to its next tooth, with everything that follows from it."""
        lat, st = self.lat, self.state
        u_pre = lat.u
        old = lat.fracture.advance(e, s_solid, lat.springs, self.tensile, self.energy,
                                   lat.grid, lat.law_of(e), lat.material.min_projection)
        dk = ((lat.fracture.factor()[e] - old) * lat.springs[e])[None]
        lat.stiffness.change(np.array([e]), dk, self.K)
        st.broken += 1
        if lat.heartbeat is not None and st.broken % BEAT_EVERY == 0:
            lat.heartbeat(self.t_a + st.lam * self.dt, f"{st.broken} fracture events in "
                                                        f"this step")
        if self.unit_push is not None:
            st.v_held = lat.crack_volume(u_pre, s_solid,
                                         self.wet & (lat.fracture.factor() < 1.0))
        self.respring(np.array([e]), dk)
        lat.events.append((self.t_a + st.lam * self.dt, e, int(lat.fracture.tooth[e]),
                           *lat.path[-1][1:]))
        if lat.slip:   # its slip caps: at the loop's top, once e is through
            st.unsettled = e
        if st.broken > lat.config["max_events"]:
            raise RuntimeError(f"more than {lat.config['max_events']} fracture events in "
                               f"one step at t = {self.t_a:g} s: shorten the coupling step")

    def run(self) -> bool:
        """Advance to the step's end (or its first crack, where asked to stop there).
        Returns whether it stopped at the first crack."""
        lat, st = self.lat, self.state
        g = lat.grid
        cmin = lat.material.min_projection
        fractures = np.isfinite(self.tensile).any()
        while True:
            if lat.safe_point is not None and (st.broken or st.switches or st.slides):
                lat.safe_point(self.state.as_dict)
            ua, ub, sa, sb = self._current()
            self._place(ua, ub, sa, sb)
            gaps = self.gaps(ua, ub) if self.closing else None
            if self.closing and self._closures_now(*gaps):
                continue
            ends = None
            if self.contacts:
                ends = self._contact_ends(ua, ub, sa, sb)
                if self._slides_now(ends):
                    continue
            e, advance, lam_next = -1, False, 1.0
            if fractures:
                strength = lat.fracture.strength(self.tensile)
                s_solid = self.solid(sa, sb, st.lam, st.dp)
                # each process searches its share of the elements; the reductions
                # make the choice the same on any number of processes
                rho = (stress_measure(s_solid, g, cmin, lat.fracture, self.mine)
                       / strength[self.mine.start:self.mine.stop])
                e, top = most_stressed(rho, self.mine.start)
                advance = top < 1.0 - TOLERANCE          # no element at its strength yet
                lam_next = st.lam
                if advance:
                    lam_next, e = next_critical(self.solid(sa, sb, 0.0, st.dp),
                                                self.solid(sa, sb, 1.0, st.dp), strength,
                                                st.lam, g, cmin, lat.fracture, self.mine)
            if self._slip_check_due(e):
                self.settle(lat.slip_tolerance, SLIP_EVENT_ITERATIONS,
                            f"after fracture event {st.broken} of the step")
                continue
            if ((self.closing or self.contacts)
                    and self._switch_comes_first(gaps, ends, lam_next, e)):
                continue                   # cracks and contacts switch at the loop's top
            if e < 0:
                break
            if advance:
                st.lam = lam_next
                self._place(ua, ub, sa, sb)
                s_solid = self.solid(sa, sb, st.lam, st.dp)
            if self._initiates(e):
                return True
            self._break(e, s_solid)
        lat.u, lat.forces, lat.eigenstrain_now = ub, sb, self.eps_b
        return False
