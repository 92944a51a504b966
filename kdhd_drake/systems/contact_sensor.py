"""The contact between a tool and its environment, read from the plant's contact results (Drake's
contact model: point pairs and hydroelastic surfaces), and the penetration from SceneGraph."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

CONTACT_SIGNALS = 8  # force on the tool (3), contact normal (3), penetration, in contact


class ContactSensor(LeafSystem):
    """Inputs ``contact_results`` (the plant's ContactResults) and ``geometry_query`` (SceneGraph's
    QueryObject); output ``contact`` (8): the contact force on the tool F_W [N] (the sum over its
    point pairs and hydroelastic surfaces), the contact normal n_W (unit, from the object into the
    tool; zero out of contact), the largest penetration depth [m], and 1 in contact, else 0.

    Evaluated in Python when read (a logger reads it once per sample). With the plant's
    ``use_sampled_output_ports = False`` the results at t are those of the plant step from t.
    """

    def __init__(self, tool_id, object_ids):
        super().__init__()
        self._tool = tool_id
        self._objects = set(object_ids)
        self._results = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._query = self.DeclareAbstractInputPort("geometry_query", AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("contact", CONTACT_SIGNALS, self._calc)

    def _calc(self, context, output):
        results = self._results.Eval(context)
        F = np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = info.point_pair()
            if pair.id_B == self._tool:
                F += info.contact_force()  # the force on body B
            elif pair.id_A == self._tool:
                F -= info.contact_force()
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            f = info.F_Ac_W().translational()  # on the body of geometry M
            if surface.id_M() == self._tool:
                F += f
            elif surface.id_N() == self._tool:
                F -= f
        depth, n = 0.0, np.zeros(3)
        for pair in self._query.Eval(context).ComputePointPairPenetration():
            if self._tool in (pair.id_A, pair.id_B) and (self._objects & {pair.id_A, pair.id_B}) and pair.depth > depth:
                depth = pair.depth
                n = pair.nhat_BA_W if pair.id_A == self._tool else -pair.nhat_BA_W  # nhat_BA: from B into A
        touching = 1.0 if (depth > 0 or np.any(F != 0)) else 0.0
        output.SetFromVector(np.concatenate([F, n, [depth, touching]]))
