"""Measured trials: OpenSim's motion files in and out (:mod:`.storage` .mot/.sto, :mod:`.trc`
markers, :mod:`.external_loads`, :mod:`.setup` tool set-ups, :mod:`.marker_set`), OpenSim's
ScaleTool (:mod:`.scale_tool`), filtering and differentiation (:mod:`.filtering`), inverse
dynamics with ground reactions (:mod:`.inverse_dynamics`), inverse kinematics of marker
trajectories (:mod:`.inverse_kinematics`), static optimisation and spinal loads of every frame
(:mod:`.static_optimization`), a whole trial from one file (:mod:`.trial`) and the commands
(:mod:`.command`).

Not here yet (issue 20): the spine rhythm.
"""
