"""The frictional contacts' part of a coupling step's event loop (:mod:`lattice.step`):
the contacts of Coulomb bases, at their elements (:mod:`lattice.friction`) or at their
nodes (:mod:`lattice.node_contact`), begin to slide and stick again as events of the
loop, each a low-rank change of the stiffness brought in by Woodbury.

Each contact set offers ``ends`` (its quantities at both ends of the step for the present
stiffness), ``due`` (the switches at the present λ), ``switch`` (make them; returns the
:class:`lattice.friction.SpringChange`) and ``next_slip`` (the next λ at which one slides).
"""
from __future__ import annotations

import numpy as np

__all__ = ["ContactEvents"]


class ContactEvents:
    """What :class:`lattice.step.CouplingStep` does with its frictional contacts
    (``self.contacts``, a list of contact sets; ``self.just_slid`` and
    ``self.slide_flips``, one array per set)."""

    def _init_contacts(self, lattice, saturation, springs, refresh: bool) -> None:
        """The step's contact sets, prepared for ``springs`` and the element
        ``saturation``, the sliding ones' stiffness in the step's matrix."""
        lat, g = lattice, lattice.grid
        self.contact = lat.contact if lat.contact else None     # at the elements
        self.nodes = lat.node_contact if lat.node_contact else None   # at the nodes
        self.contacts = [c for c in (self.contact, self.nodes) if c is not None]
        if self.contact is not None:     # its elements never fracture: springs intact
            self.contact.prepare(springs, saturation, g, lat.time, lat.forces,
                                 refresh=refresh)
        if self.nodes is not None:
            self.nodes.prepare(springs, self.inp_b["saturation"], g, lat.geometry,
                               lat.time, lat.forces, refresh=refresh)
        self.just_slid = [np.zeros(len(c.sliding), bool) for c in self.contacts]
        self.slide_flips = [np.zeros(len(c.sliding), np.int64) for c in self.contacts]
        self.lam_of_slide = -1.0

    def _contacts_in_matrix(self) -> None:
        """The sliding element contacts' lost stiffness and the node contacts' ground
        springs in the step's matrix ``self.K``."""
        stiffness = self.lat.stiffness
        if self.contact is not None and self.contact.sliding.any():
            on = np.flatnonzero(self.contact.sliding)
            axes, dk = self.contact.stiffness_change(on)
            stiffness.add(self.contact.elements[on], dk, self.K, axes)
        if self.nodes is not None:
            stiffness.add_nodal(self.nodes.dofs.ravel(), self.nodes.springs().ravel(), self.K)

    def _contact_loads(self, rhs: list) -> None:
        """Add the node contacts' ground-spring loads to the right-hand sides ``rhs``
        of the end states (PETSc order), in place."""
        if self.nodes is None:
            return
        rows = self.lat.stiffness.perm[self.nodes.dofs.ravel()]
        load = self.nodes.loads().ravel()
        for r in rhs[:2]:
            r[rows] += load

    def _contact_ends(self, ua, ub, sa, sb) -> list:
        """Each contact set's quantities at both ends of the step."""
        return [c.ends(self.lat.geometry, ua, ub, sa, sb) for c in self.contacts]

    def _slides_now(self, ends: list) -> bool:
        """Let the stuck contacts at their cap slide and the sliding ones whose slip
        turns back stick (the springs changed by Woodbury); True where any did."""
        lat, st = self.lat, self.state
        if st.lam != self.lam_of_slide:
            for just in self.just_slid:
                just[:] = False
            self.lam_of_slide = st.lam
        for c, end, just, flips in zip(self.contacts, ends, self.just_slid,
                                       self.slide_flips):
            slide, stick = c.due(end, st.lam, just, flips)
            if not (slide.size or stick.size):
                continue
            which = np.concatenate([slide, stick])
            self._apply(c.switch(slide, stick, end, st.lam))
            just[which] = True
            flips[which] += 1
            st.slides += which.size
            if st.slides > 4 * lat.config["max_events"]:
                raise RuntimeError(f"more than {4 * lat.config['max_events']} slips and "
                                   f"sticks of the sliding bases in one step at t = "
                                   f"{self.t_a:g} s: shorten the coupling step")
            return True
        return False

    def _apply(self, change) -> None:
        """Bring a :class:`lattice.friction.SpringChange` into the matrix, the factors
        and the end states."""
        stiffness = self.lat.stiffness
        if change.dofs is None:
            stiffness.change(change.elements, change.dk, self.K, change.axes)
            self.respring(change.elements, change.dk, change.axes)
            return
        stiffness.change_nodal(change.dofs, change.dk, self.K)
        self.U = None
        if stiffness.woodbury:   # the loads changed along the update's own columns
            c = np.column_stack([change.dload, change.dload])
            if self.unit_push is not None:
                c = np.column_stack([c, np.zeros(c.shape[0])])
            self.U = self.states_of(stiffness.resolve(c))

    def _next_slip(self, ends: list) -> float:
        """The next λ after the present one at which a stuck contact slides."""
        lam = np.inf
        for c, end in zip(self.contacts, ends):
            lam = min(lam, c.next_slip(end, self.state.lam))
        return lam
