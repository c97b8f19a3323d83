# Reward and search settings of the planar experiment (see toolcog/planar/params.py).
c2: 0.01              # constant of a feasible reward (eq. 16); c1 = 1 / max det(JJ^T)
beta: 0.05            # via-point penalty weight (eq. 23), per m^2 and per rad^2
via_distance: 1.3     # d_1 of eq. 22
sweep_step: 0.02      # [m] object positions checked along each push
contact_tolerance: 0.002  # [m] tool may overlap the object's outline at the contact
exploration: 1.4142135623730951   # UCT constant
template_face_min: 0.02   # [m] baseline [30]: flat face length range matched by the hand template
template_face_max: 0.06
